"""Spray uniformity of a card or paper image: the paper's GLCM features and spray-card figures.

:func:`analyse_uniformity` gives, for one image, ASM, IDM and CON (:mod:`agriplan.spray.texture`)
beside the numbers people read off spray cards:

* coverage: the share of the area darker than a threshold (Otsu's by default), per cent;
* the coefficient of variation of the mean darkness (255 - grey) across columns and across
  rows, per cent: how much the deposit changes along x and along y;
* the grey-level profile of the paper's Fig. 9 (:func:`grey_profile`).

Dark means more deposit, as on the paper's white paper sprayed with black water.

The texture features depend on the pixel size: the GLCM compares neighbouring pixels, so the same
card photographed at 3000 px and at 600 px across gives different ASM, IDM and CON. To compare
photos, crop them to the card and analyse them at one width (``width_px``): each image is first
resampled by area averaging (:func:`resample_to_width`), as if taken by a coarser camera, and every
figure of the report is computed on that working image. The report keeps both sizes.
"""

from __future__ import annotations

import csv
import enum
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import numpy.typing as npt

from agriplan._atomic import replaced_whole
from agriplan._options import parse_option
from agriplan.errors import InvalidImageError, InvalidInputError
from agriplan.spray._checks import check_int, check_number
from agriplan.spray.image import Channel, grey_channel, parse_channel, read_image
from agriplan.spray.texture import PAPER_ANGLES_RAD, PAPER_DISTANCES_PX, PAPER_LEVELS, glcm_features

__all__ = [
    "CONSTANT_IMAGE_THRESHOLD",
    "ProfileAxis",
    "UniformityReport",
    "analyse_image_file",
    "analyse_uniformity",
    "grey_profile",
    "parse_profile_axis",
    "resample_to_width",
    "write_reports_csv",
]

CONSTANT_IMAGE_THRESHOLD = 127.0
"""Threshold used when an image has one grey level only (Otsu's is undefined then)."""


class ProfileAxis(enum.StrEnum):
    """Direction of a grey-level profile in the image."""

    HORIZONTAL = "horizontal"
    """Along the central row, one value per column (the paper's Fig. 9 on our card images)."""
    VERTICAL = "vertical"
    """Down the central column, one value per row."""


def parse_profile_axis(value: str | ProfileAxis) -> ProfileAxis:
    """Turn a name into a :class:`ProfileAxis`, listing the valid values otherwise."""
    return parse_option(ProfileAxis, value, "profile axis", error=InvalidImageError)


@dataclass(frozen=True)
class UniformityReport:
    """Uniformity figures of one image.

    Attributes
    ----------
    asm, idm, con : float
        GLCM angular second moment, inverse difference moment, contrast (grey levels²).
    coverage_pct : float
        Share of pixels at or below ``threshold`` (dark = sprayed), per cent.
    threshold : float
        Grey level separating sprayed from clean (Otsu's unless given).
    cv_columns_pct, cv_rows_pct : float
        Coefficient of variation of the column means and of the row means of the darkness
        ``255 - grey``, per cent; ``nan`` on a blank (all-white) image.
    mean_grey, std_grey : float
        Mean and standard deviation of the grey levels.
    rows, cols : int
        Size of the working image every figure was computed on, pixels.
    input_rows, input_cols : int
        Size of the image as given, pixels (differs from ``rows, cols`` when resampled).
    channel : str
        Channel analysed.
    levels : int
        Grey levels of the GLCM.
    distances_px : tuple of int
        GLCM distances, pixels of the working image.
    angles_deg : tuple of float
        GLCM angles, degrees (0 = right, 90 = up).
    source : str
        File name or label.
    """

    asm: float
    idm: float
    con: float
    coverage_pct: float
    threshold: float
    cv_columns_pct: float
    cv_rows_pct: float
    mean_grey: float
    std_grey: float
    rows: int
    cols: int
    input_rows: int
    input_cols: int
    channel: str
    levels: int
    distances_px: tuple[int, ...]
    angles_deg: tuple[float, ...]
    source: str = ""

    def as_dict(self) -> dict[str, float | int | str | list[float] | None]:
        """The report as a JSON-ready dict (``nan`` becomes ``None``, tuples lists)."""
        out: dict[str, float | int | str | list[float] | None] = {}
        for key, value in self.__dict__.items():
            if isinstance(value, tuple):
                out[key] = list(value)
            else:
                out[key] = None if isinstance(value, float) and not np.isfinite(value) else value
        return out


def resample_to_width(grey: npt.ArrayLike, width_px: int) -> npt.NDArray[np.uint8]:
    """Resample a 2-D 8-bit image to ``width_px`` columns, keeping its aspect ratio.

    Each new pixel is the mean of the old pixels (and parts of pixels) it covers
    (``skimage.transform.resize_local_mean``), as a camera with larger pixels would see it; the
    means are rounded to whole grey levels. The height becomes ``round(rows · width_px / cols)``,
    at least 1. A width above the image's is refused: it would invent pixels.

    Examples
    --------
    >>> resample_to_width(np.array([[0, 10, 20, 30], [40, 50, 60, 70]], dtype=np.uint8), 2)
    array([[25, 45]], dtype=uint8)
    """
    from skimage.transform import resize_local_mean

    image = grey_channel(grey)
    width = check_int(
        "width_px", width_px, low=2, hint="the working image needs at least 2 pixels across"
    )
    rows, cols = image.shape
    if width > cols:
        raise InvalidInputError(
            f"width_px {width} is wider than the {cols} px image: resampling up would invent "
            f"pixels; compare at {cols} px or fewer (the smallest image's width)"
        )
    height = max(1, round(rows * width / cols))
    if (height, width) == (rows, cols):
        return image
    means = resize_local_mean(image.astype(np.float64), (height, width))
    return np.clip(np.rint(means), 0, 255).astype(np.uint8)


def _cv_pct(means: npt.NDArray[np.float64]) -> float:
    centre = float(means.mean())
    if centre <= 0.0:
        return float("nan")
    return float(means.std() / centre * 100.0)


def analyse_uniformity(
    image: npt.ArrayLike,
    *,
    channel: str | Channel = Channel.GREEN,
    distances_px: Sequence[int] = PAPER_DISTANCES_PX,
    angles_rad: Sequence[float] = PAPER_ANGLES_RAD,
    levels: int = PAPER_LEVELS,
    threshold: float | None = None,
    width_px: int | None = None,
    source: str = "",
) -> UniformityReport:
    """All uniformity figures of one 8-bit grey or RGB image.

    Parameters
    ----------
    image : array_like, shape (rows, cols) or (rows, cols, 3)
        8-bit image of the sprayed card (dark = deposit).
    channel : Channel or str
        Channel analysed (default green, as in the paper).
    distances_px, angles_rad, levels :
        GLCM settings (default the paper's: 1 px, 0 rad, 256 levels).
    threshold : float, optional
        Grey level at or below which a pixel counts as sprayed; default Otsu's threshold.
    width_px : int, optional
        Resample the image to this many columns first (:func:`resample_to_width`) and compute
        every figure on the result; default: the image as given. Give the same width to compare
        photos taken at different resolutions.
    source : str
        Label kept in the report.

    Returns
    -------
    UniformityReport

    Examples
    --------
    >>> card = np.full((16, 16), 255, dtype=np.uint8)
    >>> card[:, :8] = 40
    >>> analyse_uniformity(card).coverage_pct
    50.0
    """
    from skimage.filters import threshold_otsu

    chosen = parse_channel(channel)
    given = grey_channel(image, chosen)
    grey = given if width_px is None else resample_to_width(given, width_px)
    if min(grey.shape) < 2:
        resampled = "" if grey is given else f" after resampling to {width_px} px wide"
        raise InvalidImageError(
            f"the image is {grey.shape[1]} × {grey.shape[0]} pixels (wide × high){resampled}; "
            "texture needs at least 2 × 2"
        )
    features = glcm_features(grey, distances_px=distances_px, angles_rad=angles_rad, levels=levels)
    if threshold is None:
        level = (
            CONSTANT_IMAGE_THRESHOLD if grey.min() == grey.max() else float(threshold_otsu(grey))
        )
    else:
        level = check_number(
            "threshold", threshold, low=0.0, high=255.0, hint="a grey level 0..255"
        )
    darkness = 255.0 - grey.astype(np.float64)
    return UniformityReport(
        asm=features.asm,
        idm=features.idm,
        con=features.con,
        coverage_pct=float(np.mean(grey <= level) * 100.0),
        threshold=level,
        cv_columns_pct=_cv_pct(darkness.mean(axis=0)),
        cv_rows_pct=_cv_pct(darkness.mean(axis=1)),
        mean_grey=float(grey.mean()),
        std_grey=float(grey.std()),
        rows=int(grey.shape[0]),
        cols=int(grey.shape[1]),
        input_rows=int(given.shape[0]),
        input_cols=int(given.shape[1]),
        channel=chosen.value,
        levels=features.levels,
        distances_px=features.distances_px,
        angles_deg=tuple(round(math.degrees(a), 9) for a in features.angles_rad),
        source=source,
    )


def analyse_image_file(
    path: str | Path,
    *,
    channel: str | Channel = Channel.GREEN,
    distances_px: Sequence[int] = PAPER_DISTANCES_PX,
    angles_rad: Sequence[float] = PAPER_ANGLES_RAD,
    levels: int = PAPER_LEVELS,
    threshold: float | None = None,
    width_px: int | None = None,
) -> UniformityReport:
    """:func:`analyse_uniformity` of a PNG, JPEG or TIFF file (read with :func:`read_image`).

    Raises
    ------
    InvalidImageError
        The file is missing, not an image, or an image texture cannot be measured on (its
        message starts with the file name, so a batch of images says which one).
    """
    chosen = parse_channel(channel)  # a bad option is the caller's, not the file's
    if width_px is not None:
        check_int("width_px", width_px, low=2, hint="the working image needs at least 2 pixels")
    image = read_image(path)
    name = Path(path).name
    try:
        return analyse_uniformity(
            image,
            channel=chosen,
            distances_px=distances_px,
            angles_rad=angles_rad,
            levels=levels,
            threshold=threshold,
            width_px=width_px,
            source=name,
        )
    except InvalidImageError as err:
        raise InvalidImageError(f"{name}: {err}") from err


def write_reports_csv(reports: Sequence[UniformityReport], path: str | os.PathLike[str]) -> Path:
    """Write one CSV row per report, a column per figure (empty where ``nan``); return the path.

    Lists (GLCM distances, angles) are written space-separated. The file is written beside
    ``path`` and moved into place, so it appears whole or not at all.

    Raises
    ------
    InvalidInputError
        No reports, or the folder of ``path`` does not exist.
    """
    out = Path(path)
    if not reports:
        raise InvalidInputError("no uniformity reports to write; analyse at least one image")
    if not out.parent.is_dir():
        raise InvalidInputError(f"cannot write {out}: folder {out.parent} does not exist")
    columns = [f.name for f in fields(UniformityReport)]
    columns = ["source", *(c for c in columns if c != "source")]
    with replaced_whole(out) as tmp, tmp.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        for report in reports:
            row = report.as_dict()
            writer.writerow(
                {
                    k: " ".join(f"{x:g}" for x in v) if isinstance(v, list) else v
                    for k, v in row.items()
                }
            )
    return out


def grey_profile(
    image: npt.ArrayLike,
    *,
    axis: str | ProfileAxis = ProfileAxis.HORIZONTAL,
    band_px: int = 1,
    channel: str | Channel = Channel.GREEN,
) -> npt.NDArray[np.float64]:
    """Grey levels along a line through the image centre (the paper's Fig. 9).

    Parameters
    ----------
    image : array_like, shape (rows, cols) or (rows, cols, 3)
        8-bit image.
    axis : ProfileAxis or str
        ``"horizontal"`` (default): one value per column along the central row; on the card
        images of :func:`agriplan.spray.deposit.render_card` that is across the raster lines, the
        paper's "Y axial direction". ``"vertical"``: one value per row down the central column.
    band_px : int
        Width of the band averaged across the line, pixels (1 = the single central line).
    channel : Channel or str
        Channel of an RGB image.

    Returns
    -------
    numpy.ndarray of float64
        Grey level per pixel along the line, 0..255.

    Examples
    --------
    >>> img = np.arange(12, dtype=np.uint8).reshape(4, 3)
    >>> grey_profile(img).tolist()
    [3.0, 4.0, 5.0]
    >>> grey_profile(img, axis="vertical").tolist()
    [1.0, 4.0, 7.0, 10.0]
    """
    grey = grey_channel(image, channel).astype(np.float64)
    direction = parse_profile_axis(axis)
    across = grey.shape[0] if direction is ProfileAxis.HORIZONTAL else grey.shape[1]
    band = check_int("band_px", band_px, low=1, hint="a band of whole pixels")
    if band > across:
        raise InvalidImageError(f"band_px {band} is wider than the image ({across} px)")
    start = (across - band) // 2
    if direction is ProfileAxis.HORIZONTAL:
        return grey[start : start + band, :].mean(axis=0)
    return grey[:, start : start + band].mean(axis=1)
