"""The spray figures."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from agriplan.errors import InvalidInputError
from agriplan.spray.canopy import CanopyParams, generate_canopy
from agriplan.spray.follower import follow_canopy
from agriplan.spray.uniformity import analyse_uniformity
from agriplan.viz.spray import plot_cards, plot_following, plot_profiles, plot_uniformity


def test_figures_are_written(tmp_path):
    canopy = generate_canopy(CanopyParams(length_m=0.8, width_m=0.1), seed=1)
    runs = [follow_canopy(canopy, v, seed=1) for v in (0.1, 0.2)]
    out = plot_following(canopy, runs, tmp_path / "fig11.png")
    profiles = plot_profiles(
        [("a", np.full(256, 120.0)), ("b", np.linspace(0, 255, 256))], tmp_path / "fig9.png"
    )
    cards = plot_cards([("x", np.zeros((8, 8, 3), np.uint8))], tmp_path / "cards.png")
    for path in (out, profiles, cards):
        with Image.open(path) as image:
            assert image.size[0] > 300 and image.size[1] > 200


def test_following_figure_needs_runs(tmp_path):
    canopy = generate_canopy(CanopyParams(length_m=0.8, width_m=0.1), seed=1)
    with pytest.raises(InvalidInputError, match="at least one run"):
        plot_following(canopy, [], tmp_path / "x.png")


def test_uniformity_figure_checks_its_cards(tmp_path):
    card = np.tile(np.array([[40, 220]], dtype=np.uint8), (6, 5))
    report = analyse_uniformity(card, source="stripes")
    out = plot_uniformity([(report, card)], tmp_path / "u.png", axis="vertical")
    with Image.open(out) as image:
        assert image.size[0] > 600
    with pytest.raises(InvalidInputError, match="at least one image"):
        plot_uniformity([], tmp_path / "u.png")
    with pytest.raises(InvalidInputError, match=r"image 0 is 5 × 3 px .* on 10 × 6 px"):
        plot_uniformity([(report, card[:3, :5])], tmp_path / "u.png")
    with pytest.raises(InvalidInputError, match="at most 24 images, got 25"):
        plot_uniformity([(report, card)] * 25, tmp_path / "u.png")
    with pytest.raises(InvalidInputError, match="unknown profile axis"):
        plot_uniformity([(report, card)], tmp_path / "u.png", axis="up")
