"""scripts/corner_training.py: the corner-weighted training winds (issue 13's experiment)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from deploy_env.wind.distribution import WindDistribution

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "corner_training.py"
_spec = importlib.util.spec_from_file_location("corner_training_script", SCRIPT)
corner = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(corner)

PLAIN = WindDistribution.sample


def draws(sample, dist, n, start=0):
    return [sample(dist, np.random.default_rng(start + k)) for k in range(n)]


def test_corner_weight_backwind_and_sidewind_ranges():
    sample, _ = corner.corner_sampler(0.3, (0.0, 15.0), (16.5, 18.0))
    dist = WindDistribution()
    winds = np.array([d["wind"] for d in draws(sample, dist, 4000)])
    plain = np.array([d["wind"] for d in draws(PLAIN, dist, 4000)])
    moved = np.any(winds != plain, axis=1)
    # the redrawn ones lie in the corner, on both sides; the others are the plain draws
    assert np.all((winds[moved, 0] >= 0.0) & (winds[moved, 0] <= 15.0))
    assert np.all((np.abs(winds[moved, 1]) >= 16.5) & (np.abs(winds[moved, 1]) <= 18.0))
    assert 0.4 < np.mean(winds[moved, 1] > 0) < 0.6
    np.testing.assert_array_equal(winds[moved, 2], plain[moved, 2])
    p = moved.mean()
    assert abs(p - 0.3) < 4 * np.sqrt(0.3 * 0.7 / 4000), p
    # reproducible from the episode's generator
    again = np.array([d["wind"] for d in draws(sample, dist, 4000)])
    np.testing.assert_array_equal(again, winds)


def test_weight_zero_and_switched_off_are_the_plain_draws():
    dist = WindDistribution(gust=True, turbulence=True)
    for weight, on in ((0.0, True), (1.0, False)):
        sample, state = corner.corner_sampler(weight, (0.0, 15.0), (16.5, 18.0))
        state["on"] = on
        for a, b in zip(draws(sample, dist, 50), draws(PLAIN, dist, 50), strict=True):
            np.testing.assert_array_equal(a["wind"], b["wind"])
            np.testing.assert_array_equal(a["gust"]["peak"], b["gust"]["peak"])
            assert a["turbulence"] == b["turbulence"]
    # the corner redraw leaves the gust and the turbulence of the episode alone
    sample, _ = corner.corner_sampler(1.0, (0.0, 15.0), (16.5, 18.0))
    for a, b in zip(draws(sample, dist, 50), draws(PLAIN, dist, 50), strict=True):
        assert abs(a["wind"][1]) >= 16.5
        np.testing.assert_array_equal(a["gust"]["peak"], b["gust"]["peak"])
        assert a["turbulence"] == b["turbulence"]


@pytest.mark.parametrize("text", ["16.5", "a,b", "18,16.5", "nan,18", "1,2,3"])
def test_bad_ranges_name_the_variable(monkeypatch, text):
    monkeypatch.setenv("CORNER_SIDEWIND", text)
    with pytest.raises(SystemExit, match="CORNER_SIDEWIND must be 'lo,hi'"):
        corner._pair("CORNER_SIDEWIND", "16.5,18")


@pytest.mark.parametrize("text", ["-0.1", "1.5", "nan", "lots"])
def test_bad_weight_is_refused(text):
    with pytest.raises(SystemExit, match=r"CORNER_WEIGHT must be a number in \[0, 1\]"):
        corner._weight(text)


def test_corner_outside_the_wind_bounds_is_refused():
    corner.check_corner((0.0, 15.0), (16.5, 18.0))  # the default passes
    with pytest.raises(SystemExit, match="CORNER_SIDEWIND is a magnitude range"):
        corner.check_corner((0.0, 15.0), (-1.0, 18.0))
    with pytest.raises(SystemExit, match="CORNER_BACKWIND / CORNER_SIDEWIND: .*sidewind"):
        corner.check_corner((0.0, 15.0), (16.5, 1e6))
