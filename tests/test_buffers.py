"""deploy_env.envs.buffers: the step kernel's arrays as views of two flat buffers."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from deploy_env.envs.buffers import cube, flat, pack, rows, views


@njit
def _read_and_write(fbuf, ibuf):
    """Rebuild the arrays of ``_arrays()`` from the buffers, sum each, and write into them."""
    a = rows(fbuf, ibuf, 0)
    b = flat(ibuf, ibuf, 1)
    c = cube(fbuf, ibuf, 2)
    d = flat(fbuf, ibuf, 3)
    sums = (a.sum(), float(b.sum()), c.sum(), d.sum())
    a[1, 2] = -1.0
    b[0] = 99
    c[1, 0, 1] = -2.0
    d[-1] = -3.0
    return sums, a.shape, b.shape, c.shape, d.shape


def _arrays():
    rng = np.random.default_rng(0)
    return [
        rng.random((3, 4)),
        np.arange(5, dtype=np.int64),
        rng.random((2, 3, 2)),
        rng.random(7),
    ]


def test_views_hold_the_values_and_share_the_buffers():
    arrays = _arrays()
    fbuf, ibuf, views = pack(arrays)
    for a, v in zip(arrays, views, strict=True):
        assert v.dtype == a.dtype and v.shape == a.shape and v.flags.c_contiguous
        assert np.array_equal(v, a) and not np.shares_memory(v, a)
        assert np.shares_memory(v, fbuf if a.dtype == np.float64 else ibuf)
    assert fbuf.size == sum(a.size for a in arrays if a.dtype == np.float64)


def test_the_compiled_side_sees_the_same_memory():
    arrays = _arrays()
    fbuf, ibuf, views = pack(arrays)
    sums, *shapes = _read_and_write(fbuf, ibuf)
    assert shapes == [a.shape for a in arrays]
    assert sums == tuple(float(a.sum()) for a in arrays)
    assert views[0][1, 2] == -1.0 and views[1][0] == 99
    assert views[2][1, 0, 1] == -2.0 and views[3][-1] == -3.0


@pytest.mark.parametrize(
    "bad", [np.zeros(3, dtype=np.float32), np.zeros((1, 1, 1, 1)), np.zeros(())]
)
def test_unsupported_arrays_are_refused(bad):
    with pytest.raises(ValueError, match="kernel array 1: float64 or int64 of 1-3 dimensions"):
        pack([np.zeros(2), bad])


def test_views_rebuild_the_arrays_from_the_buffers_alone():
    """What a copied or unpickled batch does: its arrays from its own two buffers."""
    arrays = _arrays()
    fbuf, ibuf, _ = pack(arrays)
    fcopy, icopy = fbuf.copy(), ibuf.copy()
    rebuilt = views(fcopy, icopy, len(arrays))
    for a, v in zip(arrays, rebuilt, strict=True):
        assert v.dtype == a.dtype and v.shape == a.shape and np.array_equal(v, a)
        assert np.shares_memory(v, fcopy if a.dtype == np.float64 else icopy)
        assert not np.shares_memory(v, fbuf) and not np.shares_memory(v, ibuf)


_TRAJECTORY = """
import json, sys
import numpy as np
from deploy_env.envs.wing_deploy import WingDeployEnv
env = WingDeployEnv()
obs, _ = env.reset(seed=3)
rng = np.random.default_rng(1)
out = [obs.tolist()]
for _ in range(60):
    obs, reward, terminated, truncated, _ = env.step(int(rng.integers(2)))
    out.append(obs.tolist() + [reward, terminated, truncated] + env.state.tolist())
    if terminated or truncated:
        obs, _ = env.reset()
        out.append(obs.tolist())
print(json.dumps(out))
"""


def test_the_env_runs_as_plain_python_with_the_compiled_trajectory():
    """With NUMBA_DISABLE_JIT=1 the kernels run as plain Python (scripts/bench_physics.py
    counts the assemblies by caller that way): the buffers' views are slices there, and the
    trajectory is the compiled one, bit for bit."""
    import json
    import os
    import subprocess
    import sys

    def run(disable_jit: str) -> list:
        env = dict(os.environ, NUMBA_DISABLE_JIT=disable_jit)
        done = subprocess.run(
            [sys.executable, "-c", _TRAJECTORY], env=env, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr[-2000:]
        return json.loads(done.stdout)

    compiled, plain = run("0"), run("1")
    assert len(compiled) > 60 and plain == compiled
