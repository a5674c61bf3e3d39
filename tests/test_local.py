"""deploy_env.physics.local: work arrays on the compiled function's stack, borrowed views."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError

from deploy_env.physics.local import (
    borrowed,
    borrowed_view,
    local_array,
    local_ints,
    local_matrix,
)
from deploy_env.physics.state import NX

ROOT = Path(__file__).resolve().parents[1]


@njit
def _fill_and_read(x):
    """Two local vectors, a local matrix and local ints, written and read back."""
    a = local_array(NX)
    b = local_array(NX)
    m = local_matrix(3, 4)
    k = local_ints(5)
    for i in range(NX):
        a[i] = x[i]
        b[i] = -x[i]
    for i in range(3):
        for j in range(4):
            m[i, j] = 10.0 * i + j
    for i in range(5):
        k[i] = i * i
    row = m[2]  # a row view of a local matrix
    return a.copy(), b.copy(), m.copy(), k.copy(), row.copy(), a.flags.c_contiguous


def test_local_arrays_have_their_shape_dtype_and_own_memory():
    x = np.arange(NX, dtype=float) + 0.5
    a, b, m, k, row, contiguous = _fill_and_read(x)
    assert contiguous
    assert a.shape == (NX,) and a.dtype == np.float64 and np.array_equal(a, x)
    assert np.array_equal(b, -x)  # b is other memory than a: a was not overwritten
    assert m.shape == (3, 4) and np.array_equal(m, 10.0 * np.arange(3)[:, None] + np.arange(4))
    assert k.dtype == np.int64 and np.array_equal(k, np.arange(5) ** 2)
    assert np.array_equal(row, [20.0, 21.0, 22.0, 23.0])


@njit
def _nested(x):
    """A local array passed down to a compiled callee that writes it."""
    a = local_array(NX)
    _double_into(x, a)
    return a.sum()


@njit
def _double_into(x, out):
    for i in range(out.shape[0]):
        out[i] = 2.0 * x[i]


def test_a_local_array_can_be_passed_down():
    x = np.linspace(0.0, 1.0, NX)
    assert _nested(x) == pytest.approx(2.0 * x.sum(), rel=1e-15)


@njit
def _runtime_size(n):
    return local_array(n)


@njit
def _negative_size():
    return local_matrix(3, -1)


def test_a_size_that_is_not_a_positive_constant_is_refused_by_name():
    with pytest.raises(TypingError, match="local_array's n must be a positive compile-time"):
        _runtime_size(3)
    with pytest.raises(TypingError, match="local_matrix's cols must be a positive compile-time"):
        _negative_size()


@njit
def _through_borrowed(a, buf):
    v = borrowed(a)
    v[0] = -7.0
    m = borrowed_view(buf, 2, (2, 3))
    m[1, 2] = 99.0
    return v.sum(), m[0, 0], m.shape


def test_borrowed_views_share_the_memory():
    a = np.arange(4.0)
    buf = np.arange(10.0)
    total, m00, shape = _through_borrowed(a, buf)
    assert a[0] == -7.0 and total == pytest.approx(-7.0 + 1.0 + 2.0 + 3.0)
    assert m00 == 2.0 and shape == (2, 3) and buf[2 + 5] == 99.0


@njit
def _borrow_strided(a):
    v = borrowed(a)
    return v[1], v.shape[0]


def test_borrowed_of_a_strided_array_is_the_array_itself():
    a = np.arange(10.0)[::2]
    assert _borrow_strided(a) == (2.0, 5)


@njit
def _view_of_strided(buf):
    return borrowed_view(buf, 0, (2,))


def test_borrowed_view_refuses_a_strided_buffer():
    with pytest.raises(TypingError, match="borrowed_view needs a C-contiguous 1-D array"):
        _view_of_strided(np.arange(10.0)[::2])


def test_plain_python_gives_numpy_arrays():
    """With the JIT off (NUMBA_DISABLE_JIT=1, as the assembly count runs the kernels) the
    functions are np.empty and plain views."""
    import deploy_env.physics.local as local

    assert local.local_array(3).shape == (3,)
    assert local.local_matrix(2, 3).shape == (2, 3)
    assert local.local_ints(4).dtype == np.int64
    a = np.arange(6.0)
    assert local.borrowed(a) is a
    assert np.shares_memory(local.borrowed_view(a, 2, (2, 2)), a)


_ALLOCATIONS = """
import json
import numpy as np
from numba import njit
from numba.core.runtime import rtsys
from deploy_env.envs.batch import DeploymentBatch, _step_serial, make_config

@njit
def no_op(actions, active, fbuf, ibuf, record_info):
    return None

n = 8
batch = DeploymentBatch(make_config(), n)
rng = np.random.default_rng(0)
for i in range(n):
    batch.reset_one(i, rng, {})
active = np.ones(n, dtype=np.bool_)
actions = np.ones(n, dtype=np.int64)
fbuf, ibuf = batch._buffers
out = {}
for name, kernel in (("step", _step_serial), ("no_op", no_op)):
    kernel(actions, active, fbuf, ibuf, 0)  # compiled or loaded
    counts = []
    for k in range(12):
        actions[:] = k % 2  # engage and release: impacts, slips and located events
        before = rtsys.get_allocation_stats().alloc
        kernel(actions, active, fbuf, ibuf, 0)
        counts.append(rtsys.get_allocation_stats().alloc - before)
    out[name] = counts
print(json.dumps(out))
"""


def test_the_step_kernel_allocates_nothing_beyond_its_arguments():
    """Counted by numba's allocation statistics (NUMBA_NRT_STATS=1, read at start-up, hence a
    child process): a call of the batch's compiled step over 8 deployments, engaging and
    releasing, makes as many allocations as a compiled no-op given the same arguments (their
    unboxing); before its work arrays were local it made about 30 per env-step."""
    import json

    env = dict(os.environ, NUMBA_NRT_STATS="1", PYTHONPATH=str(ROOT))
    done = subprocess.run(
        [sys.executable, "-c", _ALLOCATIONS], env=env, capture_output=True, text=True, cwd=ROOT
    )
    assert done.returncode == 0, done.stderr[-2000:]
    counts = json.loads(done.stdout)
    assert counts["step"] == counts["no_op"], counts
