"""Straight W-area tracks, spaced one working width apart, in the track frame (along +x).

Tracks cover the W-area's whole height: the first and last strips touch its lower and upper
edges, and the remainder (when the height is not a whole number of widths) is spread over all
gaps or put on the last track (:class:`~agriplan.coverage.types.Remainder`). Each track runs
over the extent of its strip's intersection with the W-area, so that no gap is left where the
W-area's edge is oblique to it (or less far, to a share of its end that reaches past the edge:
``end_overlap``), shortened where the implement would leave the cell; an outermost track that a
side oblique to the tracks would cut short is moved inwards instead (it overlaps its neighbour
a little more).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from agriplan.coverage.types import Remainder

__all__ = ["TrackLayout", "crosses_in_one_piece", "layout_tracks", "track_offsets"]

_EPS = 1e-7
_EDGE_M = 0.01  # slivers of W-area along a strip's edge (a pass 5 mm off) add no extent


@dataclass(frozen=True)
class TrackLayout:
    """Tracks of a W-area (track frame), bottom to top, and whether each crosses in one piece."""

    lines: tuple[LineString, ...]
    offsets: tuple[float, ...]
    single_piece: bool


def track_offsets(
    ymin: float, ymax: float, width: float, remainder: Remainder, anchor: float | None = None
) -> np.ndarray:
    """Centre-line offsets (y, metres) of the tracks covering [ymin, ymax].

    With ``anchor`` (an AB line's offset) the tracks lie ``width`` apart on the AB line's
    grid, the outermost ones moved inwards so that their strip stays inside [ymin, ymax].
    """
    height = ymax - ymin
    if height <= _EPS:
        return np.array([])
    if height <= width:
        return np.array([ymin + 0.5 * height])
    lo, hi = ymin + 0.5 * width, ymax - 0.5 * width
    if anchor is not None:
        k0 = math.floor((lo - anchor) / width + 1e-9)
        k1 = math.ceil((hi - anchor) / width - 1e-9)
        ys = anchor + width * np.arange(k0, k1 + 1)
        ys = np.clip(ys, lo, hi)
        keep = np.concatenate([[True], np.diff(ys) > 1e-6])
        return ys[keep]
    n = math.ceil(height / width - 1e-9)
    if remainder is Remainder.SPREAD:
        return np.linspace(lo, hi, n)
    ys = lo + width * np.arange(n)
    ys[-1] = hi
    return ys


def layout_tracks(
    w_area: Polygon,
    cell: Polygon,
    width: float,
    remainder: Remainder,
    anchor: float | None = None,
    end_overlap: float = 1.0,
) -> TrackLayout:
    """Lay the W-area tracks (track frame, tracks along +x).

    Parameters
    ----------
    w_area : Polygon
        The working area, metres, track frame.
    cell : Polygon
        The cell: no implement strip may leave it.
    width : float
        Working width, metres.
    remainder : Remainder
        Spread or shift the remainder.
    anchor : float, optional
        Offset of an AB line the tracks must align on.
    end_overlap : float
        Share of a track's end that reaches past the W-area's edge where the edge is oblique
        to the track: 1 ends it where its far corner meets the edge (no gap), 0.5 at its
        centre line, 0 where its near corner does (no overlap).
    """
    if w_area.is_empty:
        return TrackLayout((), (), True)
    x0, ymin, x1, ymax = w_area.bounds
    ys = track_offsets(ymin, ymax, width, Remainder(remainder), anchor)
    if len(ys) == 0:
        return TrackLayout((), (), True)
    half = 0.5 * width
    # a hair narrower than the implement: a W-area edge along a strip's edge adds no extent
    strips = shapely.box(x0 - 1.0, ys - half + _EDGE_M, x1 + 1.0, ys + half - _EDGE_M)
    pieces = shapely.intersection(strips, w_area)
    lines: list[LineString] = []
    offsets: list[float] = []
    single = True
    tiny = (
        width * width
    )  # crumbs of W-area left beside rounded headland corners do not split a track
    spans: list[tuple[float, float, float]] = []
    for y, piece in zip(ys, pieces, strict=True):
        parts = [g for g in getattr(piece, "geoms", [piece]) if g.area > tiny]
        if not parts:
            continue
        if len(parts) > 1:
            single = False
        a = min(g.bounds[0] for g in parts)
        b = max(g.bounds[2] for g in parts)
        spans.append((float(y), a, b))
    if not spans:
        return TrackLayout((), (), single)
    if end_overlap < 1.0:
        spans = _ends_at_share(spans, w_area, half, end_overlap)
    arr = np.array(spans)
    rects = shapely.box(arr[:, 1], arr[:, 0] - half, arr[:, 2], arr[:, 0] + half)
    outside = shapely.area(shapely.difference(rects, cell))
    last = len(spans) - 1
    for k, ((y, a, b), out) in enumerate(zip(spans, outside, strict=True)):
        if out > 1e-6 * half * (b - a + 1):
            span = (a, b)
            a, b = _inside_extent(cell, a, b, y, half)
            if (
                anchor is None
                and k in (0, last)
                and last > 0
                and b - a < KEEP_SHARE * (span[1] - span[0])
            ):
                # the neighbour where it ends up: the first track may have moved already
                neighbour = spans[1][0] if k == 0 else (offsets[-1] if offsets else spans[-2][0])
                gap = abs(neighbour - y)
                y, a, b = _moved_inward(
                    w_area, cell, (y, a, b), half, 1.0 if k == 0 else -1.0, gap, tiny
                )
        if b - a <= 1e-6:
            continue
        lines.append(LineString([(a, y), (b, y)]))
        offsets.append(y)
    return TrackLayout(tuple(lines), tuple(offsets), single)


_END_LINES = 9  # lines across a strip whose crossings of the W-area's edge place its ends


def _ends_at_share(
    spans: list[tuple[float, float, float]], w_area: Polygon, half: float, share: float
) -> list[tuple[float, float, float]]:
    """Spans ``(y, a, b)`` with each end moved in to where ``share`` of the track's end
    cross-section lies past the W-area's edge: the quantile, over lines across the strip, of
    where each line enters and leaves the W-area (the lines' crossings run linearly across a
    straight oblique edge, so the quantile is exact there)."""
    arr = np.array(spans)
    lateral = np.linspace(-half, half, _END_LINES)
    first, last = _line_extents((arr[:, 0:1] + lateral[None, :]).ravel(), w_area)
    first = np.where(np.isfinite(first), first, np.nan).reshape(len(spans), -1)
    last = np.where(np.isfinite(last), last, np.nan).reshape(len(spans), -1)
    crossed = np.isfinite(first).any(axis=1)
    start = np.full(len(spans), -np.inf)
    end = np.full(len(spans), np.inf)
    if crossed.any():
        start[crossed] = _row_quantile(first[crossed], 1.0 - share)
        end[crossed] = _row_quantile(last[crossed], share)
    a = np.maximum(arr[:, 1], start)
    b = np.minimum(arr[:, 2], end)
    b = np.maximum(a, b)  # ends that cross: no length left (a pointed tip), the track goes
    return [(float(y), float(lo), float(hi)) for y, lo, hi in zip(arr[:, 0], a, b, strict=True)]


def _row_quantile(values: np.ndarray, q: float) -> np.ndarray:
    """The ``q`` quantile (linear interpolation) of each row's values that are not NaN; every
    row has at least one (:func:`numpy.nanquantile`, without its per-row loop)."""
    ordered = np.sort(values, axis=1)  # NaNs last
    count = np.isfinite(values).sum(axis=1)
    pos = q * (count - 1)
    lo = np.floor(pos).astype(int)
    hi = np.minimum(lo + 1, count - 1)
    rows = np.arange(len(values))
    frac = pos - lo
    return ordered[rows, lo] * (1.0 - frac) + ordered[rows, hi] * frac


def _line_extents(ys: np.ndarray, poly: Polygon) -> tuple[np.ndarray, np.ndarray]:
    """Where each horizontal line ``y = ys[i]`` first enters and last leaves ``poly``
    (``inf``/``-inf`` for a line that misses it): every boundary edge is crossed with the lines
    whose ``y`` its span holds, found by a sorted search (linear in edges plus crossings)."""
    order = np.argsort(ys)
    sorted_ys = ys[order]
    edges = [np.asarray(r.coords) for r in (poly.exterior, *poly.interiors)]
    p0 = np.concatenate([e[:-1] for e in edges])
    p1 = np.concatenate([e[1:] for e in edges])
    lo = np.minimum(p0[:, 1], p1[:, 1])
    hi = np.maximum(p0[:, 1], p1[:, 1])
    i0 = np.searchsorted(sorted_ys, lo, side="left")
    i1 = np.searchsorted(sorted_ys, hi, side="right")
    counts = np.maximum(i1 - i0, 0)
    first = np.full(len(ys), np.inf)
    last = np.full(len(ys), -np.inf)
    if counts.sum() == 0:
        return first, last
    edge = np.repeat(np.arange(len(p0)), counts)
    offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    line = order[np.repeat(i0, counts) + offsets]
    dy = p1[edge, 1] - p0[edge, 1]
    t = np.where(dy != 0.0, (ys[line] - p0[edge, 1]) / np.where(dy != 0.0, dy, 1.0), 0.0)
    x = p0[edge, 0] + t * (p1[edge, 0] - p0[edge, 0])
    np.minimum.at(first, line, x)
    np.maximum.at(last, line, x)
    return first, last


KEEP_SHARE = 0.9
"""An outermost track kept inside the cell over less than this share of its strip is moved
inwards (a side slightly oblique to the tracks would otherwise cut it short or drop it)."""
_INWARD_STEPS = (0.25, 0.5, 0.75)


def _moved_inward(
    w_area: Polygon,
    cell: Polygon,
    track: tuple[float, float, float],
    half: float,
    sign: float,
    gap: float,
    tiny: float,
) -> tuple[float, float, float]:
    """The outermost ``track`` (y, a, b) moved towards the inner tracks (``sign``), by less
    than the ``gap`` to its neighbour (the order of the tracks stays), by the least share of a
    width that keeps it inside the cell over :data:`KEEP_SHARE` of the longest extent any move
    gives, and where it still crosses the W-area in one piece (pieces up to ``tiny`` m² do not
    count); unmoved when no move makes it longer."""
    y, a, b = track
    x0, _, x1, _ = w_area.bounds
    best = [track]
    for share in _INWARD_STEPS:
        move = share * 2.0 * half
        if move >= gap - 1e-6:
            break
        yy = y + sign * move
        piece = shapely.intersection(shapely.box(x0 - 1.0, yy - half, x1 + 1.0, yy + half), w_area)
        parts = [g for g in getattr(piece, "geoms", [piece]) if g.area > tiny]
        if len(parts) != 1:
            continue
        aa, _, bb, _ = parts[0].bounds
        aa, bb = _inside_extent(cell, aa, bb, yy, half)
        best.append((yy, aa, bb))
    longest = max(bb - aa for _, aa, bb in best)
    if longest <= max(0.0, b - a):
        return track
    return next(t for t in best if t[2] - t[1] >= KEEP_SHARE * longest)


def _inside_extent(cell: Polygon, a: float, b: float, y: float, half: float) -> tuple[float, float]:
    """Shrink [a, b] so that the implement's strip [a, b] x [y-half, y+half] stays in ``cell``."""
    rect = shapely.box(a, y - half, b, y + half)
    out = rect.difference(cell)
    if out.area <= 1e-6 * half * (b - a + 1):
        return a, b
    mid = 0.5 * (a + b)
    for g in getattr(out, "geoms", [out]):
        if g.area <= 1e-9:
            continue
        gx0, _, gx1, _ = g.bounds
        if 0.5 * (gx0 + gx1) < mid:
            a = max(a, gx1)
        else:
            b = min(b, gx0)
    return a, b


def crosses_in_one_piece(cell: Polygon, width: float) -> bool:
    """Whether every line along +x, one width apart, crosses ``cell`` in one piece.

    Pieces shorter than one width (a line grazing a slightly bent edge) do not count.
    """
    x0, y0, x1, y1 = cell.bounds
    ys = np.arange(y0 + 0.5 * width, y1, width)
    if len(ys) == 0:
        return True
    lines = shapely.linestrings(
        np.stack(
            [
                np.column_stack([np.full_like(ys, x0 - 1), ys]),
                np.column_stack([np.full_like(ys, x1 + 1), ys]),
            ],
            axis=1,
        )
    )
    parts = shapely.intersection(lines, cell)
    for g in parts:
        pieces = [p for p in getattr(g, "geoms", [g]) if p.length > width]
        if len(pieces) > 1:
            return False
    return True
