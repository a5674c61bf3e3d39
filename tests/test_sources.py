"""The wind corners (agents/scenarios/corners.py, one declaration for every user) and the
training-scenario sources."""

from __future__ import annotations

import numpy as np
import pytest

from agents.scenarios.corners import CORNER, STRONG_CORNER, WindCorner
from deploy_env.wind.distribution import WindDistribution


# ---- the corners ------------------------------------------------------------------------------
def test_each_user_of_a_corner_gets_the_winds_it_had():
    from agents import release_option_data
    from agents.training import distill

    # the distillation pool's corner part: one side of CORNER, as it was written out
    assert distill.CORNER_WINDS == WindDistribution(backwind=(0.0, 15.0), sidewind=(16.5, 18.0))
    # the release option's two sides of STRONG_CORNER
    assert release_option_data.CORNER_POS == WindDistribution(
        backwind=(0.0, 18.0), sidewind=(17.0, 25.0)
    )
    assert release_option_data.CORNER_NEG == WindDistribution(
        backwind=(0.0, 18.0), sidewind=(-25.0, -17.0)
    )
    winds = [[0.0, 17.0, 0.0], [-0.1, 20.0, 0.0], [5.0, -16.9, 0.0], [18.0, -25.0, 1.0]]
    scen = [{"wind": w} for w in winds]
    np.testing.assert_array_equal(release_option_data.is_corner(scen), [True, False, False, True])
    assert CORNER.backwind == (0.0, 15.0) and CORNER.sidewind == (16.5, 18.0)
    assert STRONG_CORNER.backwind == (0.0, 18.0) and STRONG_CORNER.sidewind == (17.0, 25.0)


def test_a_corner_redraw_is_the_experiments_draw():
    """backwind, then the side, then the magnitude, from the one generator."""
    for k in range(20):
        g, ref = np.random.default_rng(k), np.random.default_rng(k)
        w = CORNER.redraw([1.0, 2.0, 3.0], g)
        b = ref.uniform(0.0, 15.0)
        s = (1.0 if ref.random() >= 0.5 else -1.0) * ref.uniform(16.5, 18.0)
        np.testing.assert_array_equal(w, [b, s, 3.0])


def test_a_corner_outside_the_wind_bounds_is_refused():
    with pytest.raises(ValueError, match="magnitude range"):
        WindCorner(backwind=(0.0, 15.0), sidewind=(-1.0, 18.0))
    with pytest.raises(ValueError, match="sidewind"):
        WindCorner(backwind=(0.0, 15.0), sidewind=(16.5, 1e6))
    with pytest.raises(ValueError, match="backwind"):
        WindCorner(backwind=(15.0, 0.0), sidewind=(16.5, 18.0))
