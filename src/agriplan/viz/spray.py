"""Figures of the spray experiments: Fig. 9 (grey-level profiles), Fig. 11 (canopy following).

:func:`plot_uniformity` draws the Fig. 9 profile of each analysed photo beside the photo.

Drawn on :class:`matplotlib.figure.Figure` objects, so no GUI backend is needed.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from agriplan.errors import InvalidInputError
from agriplan.spray.canopy import Canopy
from agriplan.spray.follower import DEFAULT_TARGET_DISTANCE_M, FollowResult
from agriplan.spray.uniformity import (
    ProfileAxis,
    UniformityReport,
    grey_profile,
    parse_profile_axis,
)
from agriplan.viz._files import save_figure

__all__ = [
    "MAX_UNIFORMITY_PANELS",
    "plot_cards",
    "plot_following",
    "plot_profiles",
    "plot_uniformity",
]

MAX_UNIFORMITY_PANELS = 24
"""Most images :func:`plot_uniformity` draws into one figure."""


def plot_profiles(
    profiles: Sequence[tuple[str, npt.NDArray[np.float64]]], path: str | Path, *, title: str = ""
) -> Path:
    """Grey level against pixel number for each labelled profile (the paper's Fig. 9).

    Parameters
    ----------
    profiles : sequence of (label, profile)
        Grey levels 0..255 along a line of the image.
    path : str or pathlib.Path
        PNG file to write.
    title : str
        Figure title.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 3.6), layout="constrained")
    ax = fig.add_subplot()
    for label, profile in profiles:
        ax.plot(np.arange(profile.size), profile, lw=1.0, label=label)
    ax.set_xlabel("pixel number (across the spray lines)")
    ax.set_ylabel("grey level (0 = black)")
    ax.set_ylim(0, 255)
    ax.set_title(title or "Spray uniformity: grey-level profiles (cf. Ogawa et al., Fig. 9)")
    ax.legend()
    return save_figure(fig, path, dpi=120)


def plot_following(
    canopy: Canopy,
    runs: Sequence[FollowResult],
    path: str | Path,
    *,
    target_distance_m: float = DEFAULT_TARGET_DISTANCE_M,
) -> Path:
    """Nozzle paths below the canopy at each speed (the paper's Fig. 11).

    The canopy underside is drawn along the followed line, no-leaf spots marked; each run's
    nozzle path is drawn shifted up by the target distance so that it lies on the canopy where the
    follower is exact. Lengths are shown in millimetres.
    """
    from matplotlib.figure import Figure

    if not runs:
        raise InvalidInputError("plot_following needs at least one run; pass the follower results")
    x, height, gap = canopy.profile(runs[0].y_m)
    fig = Figure(figsize=(8.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(x * 1000, height * 1000, color="tab:green", lw=2.0, label="canopy underside")
    if gap.any():
        ax.plot(
            x[gap] * 1000, height[gap] * 1000, "x", color="tab:olive", ms=3, label="no-leaf spot"
        )
    for run in runs:
        label = (
            f"{run.speed_mps * 1000:.0f} mm/s (RMS {run.error.rms_m * 1000:.1f} mm, "
            f"{run.error.share_within * 100:.0f} % within ±{run.error.tolerance_m * 1000:.0f} mm)"
        )
        ax.plot(run.x_m * 1000, (run.z_m + target_distance_m) * 1000, lw=1.0, label=label)
    ax.set_xlabel("x along the row (mm)")
    ax.set_ylabel("height (mm); nozzle shown + target distance")
    ax.set_title("Canopy following at three speeds (cf. Ogawa et al., Fig. 11)")
    ax.legend(fontsize=8)
    return save_figure(fig, path, dpi=120)


def plot_cards(cards: Sequence[tuple[str, npt.NDArray[np.uint8]]], path: str | Path) -> Path:
    """The camera images side by side with their labels."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3.2 * len(cards), 3.4), layout="constrained")
    for i, (label, image) in enumerate(cards):
        ax = fig.add_subplot(1, len(cards), i + 1)
        ax.imshow(image, cmap="gray", vmin=0, vmax=255)
        ax.set_title(label)
        ax.set_axis_off()
    return save_figure(fig, path, dpi=120)


def plot_uniformity(
    cards: Sequence[tuple[UniformityReport, npt.NDArray[np.uint8]]],
    path: str | Path,
    *,
    axis: str | ProfileAxis = ProfileAxis.HORIZONTAL,
) -> Path:
    """One row per image: the working image and its grey-level profiles (cf. Fig. 9).

    Parameters
    ----------
    cards : sequence of (report, grey image)
        Each image's report and the 2-D working image the report was computed on.
    path : str or pathlib.Path
        Figure file (.png, .svg, .pdf or .jpg).
    axis : ProfileAxis or str
        ``"horizontal"``: profiles along the rows, one value per column; ``"vertical"``: down the
        columns. The central line is drawn thin, the mean of all lines thick; the image marks
        the central line.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    from matplotlib.figure import Figure

    if not cards:
        raise InvalidInputError("plot_uniformity needs at least one image; pass the analysed cards")
    if len(cards) > MAX_UNIFORMITY_PANELS:
        raise InvalidInputError(
            f"a uniformity figure shows at most {MAX_UNIFORMITY_PANELS} images, got {len(cards)}; "
            "plot them in several runs"
        )
    direction = parse_profile_axis(axis)
    fig = Figure(figsize=(10.0, 3.0 * len(cards)), layout="constrained")
    for i, (report, image) in enumerate(cards):
        grey = np.asarray(image)
        if grey.shape != (report.rows, report.cols):
            raise InvalidInputError(
                f"image {i} is {grey.shape[1]} × {grey.shape[0]} px but its report was computed "
                f"on {report.cols} × {report.rows} px; pass the working image"
            )
        shown = fig.add_subplot(len(cards), 3, 3 * i + 1)
        shown.imshow(grey, cmap="gray", vmin=0, vmax=255, interpolation="antialiased")
        centre = (grey.shape[0] if direction is ProfileAxis.HORIZONTAL else grey.shape[1]) // 2
        line = shown.axhline if direction is ProfileAxis.HORIZONTAL else shown.axvline
        line(centre, color="tab:red", lw=0.8, ls="--")
        shown.set_title(report.source or f"image {i + 1}", fontsize=9)
        shown.set_xticks([])
        shown.set_yticks([])
        ax = fig.add_subplot(len(cards), 3, (3 * i + 2, 3 * i + 3))
        central = grey_profile(grey, axis=direction)
        mean = grey.mean(axis=0 if direction is ProfileAxis.HORIZONTAL else 1)
        ax.plot(np.arange(central.size), central, lw=0.6, color="0.55", label="central line")
        ax.plot(np.arange(mean.size), mean, lw=1.6, color="tab:blue", label="mean of all lines")
        ax.set_ylim(0, 255)
        ax.set_xlim(0, max(1, central.size - 1))
        along = "column" if direction is ProfileAxis.HORIZONTAL else "row"
        ax.set_xlabel(f"{along} (pixel of the {report.cols} × {report.rows} px working image)")
        ax.set_ylabel("grey level (0 = black)")
        resampled = (
            ""
            if (report.rows, report.cols) == (report.input_rows, report.input_cols)
            else f", resampled from {report.input_cols} × {report.input_rows} px"
        )
        ax.set_title(
            f"ASM {report.asm:.5f}, IDM {report.idm:.4f}, CON {report.con:.2f}, "
            f"coverage {report.coverage_pct:.1f} %{resampled}",
            fontsize=9,
        )
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.suptitle("Spray uniformity: grey-level profiles (cf. Ogawa et al., Fig. 9)")
    return save_figure(fig, path, dpi=110)
