"""Coverage, coefficients of variation and the grey-level profile."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from skimage.filters import threshold_otsu

from agriplan.errors import InvalidImageError, InvalidInputError
from agriplan.spray.uniformity import (
    analyse_image_file,
    analyse_uniformity,
    grey_profile,
    resample_to_width,
    write_reports_csv,
)


def test_coverage_with_a_fixed_threshold_counts_dark_pixels():
    rng = np.random.default_rng(1)
    image = rng.integers(0, 256, (40, 50)).astype(np.uint8)
    report = analyse_uniformity(image, threshold=100)
    assert report.coverage_pct == pytest.approx(100.0 * np.count_nonzero(image <= 100) / image.size)
    assert report.threshold == 100


def test_default_threshold_is_otsus():
    rng = np.random.default_rng(2)
    image = np.where(rng.random((64, 64)) < 0.3, 40, 210).astype(np.uint8)
    image = np.clip(image + rng.integers(-20, 21, image.shape), 0, 255).astype(np.uint8)
    report = analyse_uniformity(image)
    assert report.threshold == pytest.approx(threshold_otsu(image))
    assert report.coverage_pct == pytest.approx(100.0 * np.mean(image <= threshold_otsu(image)))
    assert 25.0 < report.coverage_pct < 35.0


def test_blank_and_black_cards():
    white = analyse_uniformity(np.full((8, 8), 255, dtype=np.uint8))
    black = analyse_uniformity(np.zeros((8, 8), dtype=np.uint8))
    assert white.coverage_pct == 0.0 and black.coverage_pct == 100.0
    assert np.isnan(white.cv_columns_pct) and white.as_dict()["cv_columns_pct"] is None
    assert black.cv_columns_pct == 0.0


def test_cv_across_columns_and_rows():
    darkness_by_column = np.array([50.0, 100.0, 150.0, 100.0])
    image = np.tile(255 - darkness_by_column, (6, 1)).astype(np.uint8)
    report = analyse_uniformity(image)
    expected = darkness_by_column.std() / darkness_by_column.mean() * 100
    assert report.cv_columns_pct == pytest.approx(expected)
    assert report.cv_rows_pct == pytest.approx(0.0)


def test_profile_reads_the_central_line():
    image = np.arange(35, dtype=np.uint8).reshape(5, 7)
    np.testing.assert_array_equal(grey_profile(image), image[2])
    np.testing.assert_array_equal(grey_profile(image, axis="vertical"), image[:, 3])
    np.testing.assert_allclose(grey_profile(image, band_px=3), image[1:4].mean(axis=0))
    with pytest.raises(InvalidImageError, match="choose one of horizontal, vertical"):
        grey_profile(image, axis="diagonal")
    with pytest.raises(InvalidImageError, match="wider than the image"):
        grey_profile(image, band_px=9)


def test_one_pixel_wide_image_is_refused():
    with pytest.raises(InvalidImageError, match="at least 2 × 2"):
        analyse_uniformity(np.zeros((5, 1), dtype=np.uint8))


def test_real_photo(examples):
    report = analyse_image_file(examples / "spray" / "brick.png")
    assert (report.rows, report.cols, report.source) == (512, 512, "brick.png")
    assert 0 < report.asm < 1 and 0 < report.idm < 1 and report.con > 0


@settings(max_examples=40, deadline=None)
@given(
    rows=st.integers(1, 6),
    cols=st.integers(2, 6),
    factor=st.integers(2, 4),
    seed=st.integers(0, 2**16),
)
def test_resampling_down_by_a_whole_factor_is_the_rounded_block_mean(rows, cols, factor, seed):
    image = np.random.default_rng(seed).integers(0, 256, (rows * factor, cols * factor))
    image = image.astype(np.uint8)
    out = resample_to_width(image, cols)
    blocks = image.reshape(rows, factor, cols, factor).astype(np.float64).mean(axis=(1, 3))
    assert out.shape == (rows, cols) and out.dtype == np.uint8
    assert np.all(np.abs(out - blocks) <= 0.5 + 1e-9)


def test_a_card_photographed_finer_gives_the_same_texture_at_the_same_width():
    rng = np.random.default_rng(3)
    card = np.where(rng.random((64, 48)) < 0.3, 40, 230).astype(np.uint8)
    finer = np.kron(card, np.ones((5, 5), dtype=np.uint8))  # each pixel seen as 5 × 5
    native, fine = analyse_uniformity(card), analyse_uniformity(finer)
    assert fine.con < native.con / 3  # neighbours in the finer photo are mostly alike
    resampled = analyse_uniformity(finer, width_px=48)
    for name in ("asm", "idm", "con", "coverage_pct", "cv_columns_pct", "cv_rows_pct"):
        assert getattr(resampled, name) == pytest.approx(getattr(native, name), rel=1e-12)
    assert (resampled.rows, resampled.cols) == (64, 48)
    assert (resampled.input_rows, resampled.input_cols) == (320, 240)
    assert (native.input_rows, native.input_cols) == (native.rows, native.cols) == (64, 48)


def test_report_names_its_settings():
    card = np.tile(np.array([[30, 220]], dtype=np.uint8), (6, 4))
    report = analyse_uniformity(
        card, channel="luma", distances_px=(1, 2), angles_rad=(0.0, np.pi / 2), levels=8
    )
    assert report.channel == "luma" and report.levels == 8
    assert report.distances_px == (1, 2) and report.angles_deg == (0.0, 90.0)
    assert report.as_dict()["angles_deg"] == [0.0, 90.0]


@pytest.mark.parametrize(
    ("width", "message"),
    [(1, "width_px must be at least 2"), (2.5, "width_px must be a whole number"),
     (True, "width_px must be a whole number")],
)  # fmt: skip
def test_bad_working_width_is_refused(width, message):
    with pytest.raises(InvalidInputError, match=message):
        analyse_uniformity(np.zeros((4, 4), dtype=np.uint8), width_px=width)


def test_resampling_to_a_sliver_is_refused():
    with pytest.raises(
        InvalidImageError, match=r"10 × 1 pixels \(wide × high\) after resampling to 10 px wide"
    ):
        analyse_uniformity(np.zeros((2, 100), dtype=np.uint8), width_px=10)


def test_resampling_up_is_refused():
    from agriplan.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="wider than the 300 px image"):
        resample_to_width(np.zeros((200, 300), dtype=np.uint8), 5000)
    assert resample_to_width(np.zeros((200, 300), dtype=np.uint8), 300).shape == (200, 300)


def test_reports_csv_round_trip_and_atomic_write(tmp_path, examples, monkeypatch):
    brick = analyse_image_file(examples / "spray" / "brick.png", width_px=128)
    blank = analyse_uniformity(np.full((4, 4), 255, dtype=np.uint8), source="blank")
    out = write_reports_csv([brick, blank], tmp_path / "u.csv")
    with out.open(newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert [r["source"] for r in rows] == ["brick.png", "blank"]
    assert float(rows[0]["con"]) == brick.con and float(rows[0]["asm"]) == brick.asm
    assert (rows[0]["cols"], rows[0]["rows"], rows[0]["input_cols"]) == ("128", "128", "512")
    assert rows[1]["cv_columns_pct"] == ""  # nan on a blank card
    before = out.read_bytes()

    def broken(self, row):
        raise OSError("disk full")

    monkeypatch.setattr(csv.DictWriter, "writerow", broken)
    with pytest.raises(OSError, match="disk full"):
        write_reports_csv([blank], out)
    assert out.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["u.csv"]
    with pytest.raises(InvalidInputError, match="no uniformity reports"):
        write_reports_csv([], out)
    with pytest.raises(InvalidInputError, match=r"folder .* does not exist"):
        write_reports_csv([blank], tmp_path / "no" / "u.csv")
