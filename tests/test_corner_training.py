"""experiments/corner_training.py: the corner-weighted training winds (issue 13's experiment),
its variables and the source it gives train.py (agents.training.sources.CornerMixture)."""

from __future__ import annotations

import pytest

from agents.scenarios.corners import CORNER, WindCorner
from agents.training.sources import CornerMixture
from experiments import corner_training as corner


def test_the_variables_make_the_corner_mixture(monkeypatch):
    for name in ("CORNER_WEIGHT", "CORNER_BACKWIND", "CORNER_SIDEWIND"):
        monkeypatch.delenv(name, raising=False)
    src = corner.source_from_environment()
    assert isinstance(src, CornerMixture)
    assert src.weight == 0.3 and src.corner == CORNER  # the defaults: the declared corner
    monkeypatch.setenv("CORNER_WEIGHT", "0.5")
    monkeypatch.setenv("CORNER_BACKWIND", "2,14")
    monkeypatch.setenv("CORNER_SIDEWIND", "17,18")
    src = corner.source_from_environment()
    assert src.weight == 0.5 and src.corner == WindCorner((2.0, 14.0), (17.0, 18.0))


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
