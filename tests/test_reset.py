"""A batch's reset against the same start built from scratch: the launch state and its validity
bounds are kept per (parameters, launch speed) pair (``DeploymentBatch._launch``) and the
episode's rows written by one compiled call (``_start_episode``); every row must be what the
physics functions give for that deployment's parameters and wind, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from deploy_env.envs.batch import DeploymentBatch
from deploy_env.envs.config import make_config
from deploy_env.physics.cache import NCACHE
from deploy_env.physics.constraints import FREE
from deploy_env.physics.integrator import new_metrics, resolve_contacts
from deploy_env.physics.simulate import initial_state
from deploy_env.physics.state import STATE
from deploy_env.physics.validity import (
    VB,
    launch_bounds,
    validity_bounds,
    wind_speed_bound,
    with_wind,
)


def reference_start(batch: DeploymentBatch, i: int):
    """(X, MODE, MET, CACHE, VBND) of deployment i's start, from its scenario's parameters."""
    cfg, sc = batch.config, batch.scenarios[i]
    stiffness = math.inf if sc["stiffness"] == "rigid" else sc["stiffness"]
    params = cfg.params.replace(
        air_density=sc["air_density"],
        spring_preload=sc["spring_preload"],
        wing_stiffness=stiffness,
    )
    np.testing.assert_array_equal(batch.P[i], params.pack())
    x = initial_state(params, sc["launch_speed"])
    bounds = validity_bounds(params, x, wind_speed_bound(batch.W[i]))
    mode = np.array([FREE, FREE, 0], dtype=np.int64)
    met, cache = new_metrics(), np.zeros(NCACHE)
    resolve_contacts(x, 0.0, batch.P[i], batch.W[i], mode, params.rigid, met, cache)
    return x, mode, met, cache, bounds


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"randomize": True},
        {"stiffness": 600.0, "randomize": True},
        {"wind": {"gust": True, "turbulence": True}},
    ],
    ids=["default", "randomized", "elastic-randomized", "gust-turbulence"],
)
def test_reset_rows_equal_a_start_from_scratch(kwargs):
    batch = DeploymentBatch(make_config(**kwargs), 3)
    rng = np.random.default_rng(11)
    for k in range(3 * DeploymentBatch.LAUNCHES + 5):
        i = k % 3
        if k >= 3:  # the slot has run: its rows hold a stepped state, not the launch
            batch.step(np.ones(3, dtype=np.int64), np.ones(3, dtype=bool))
        batch.reset_one(i, rng, {})
        x, mode, met, cache, bounds = reference_start(batch, i)
        for name, want in (("X", x), ("MODE", mode), ("MET", met), ("CACHE", cache)):
            got = getattr(batch, name)[i]
            assert got.tobytes() == want.tobytes(), name
        assert batch.VBND[i].tobytes() == bounds.tobytes()
        assert batch.T[i] == 0.0 and batch.steps[i] == 0 and not batch.prev[i].any()
    # a batch whose episodes draw their parameters keeps a bounded number of launches, and
    # stepping never writes into them
    assert 1 <= len(batch._launches) <= DeploymentBatch.LAUNCHES
    for x0, launch in batch._launches.values():
        assert not x0.flags.writeable and not launch.flags.writeable


def test_launch_speed_option_and_reuse():
    """A reset option's launch speed gets its own launch; the same pair is computed once."""
    batch = DeploymentBatch(make_config(), 2)
    rng = np.random.default_rng(3)
    batch.reset_one(0, rng, {})
    batch.reset_one(1, rng, {"launch_speed": 22.5})
    assert len(batch._launches) == 2
    first = {key: value[0] for key, value in batch._launches.items()}
    for k in range(6):
        batch.reset_one(k % 2, rng, {"launch_speed": 22.5} if k % 2 else {})
    assert {key: value[0] for key, value in batch._launches.items()}.keys() == first.keys()
    assert all(batch._launches[key][0] is first[key] for key in first)
    assert batch.X[1][STATE.U] == 22.5  # the launch state's forward speed


def test_with_wind_adds_only_the_wind_part():
    cfg = make_config()
    x = initial_state(cfg.params, 30.0)
    launch = launch_bounds(cfg.params, x)
    assert launch[VB.V_REF] == 30.0
    for wind in (0.0, 7.25, 41.0):
        bounds = with_wind(launch, wind)
        assert bounds[VB.V_REF] == 30.0 + 2.0 * wind + 1.0
        others = np.arange(len(bounds)) != VB.V_REF
        assert bounds[others].tobytes() == launch[others].tobytes()
    assert launch[VB.V_REF] == 30.0  # not changed
