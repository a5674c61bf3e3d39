"""deploy_env.seed_sequence: NumPy's SeedSequence and generators, computed faster, the same."""

import numpy as np
import pytest

from deploy_env.seed_sequence import SmallSeed, seed_generator
from deploy_env.streams import EpisodeStreams

# the word boundaries of the entropy and of the key, and random values across their ranges
_rng = np.random.default_rng(20261224)
ENTROPIES = (
    [0, 1, 2**31, 2**32 - 1, 2**32, 2**32 + 1, 2**63 - 1, 2**63, 2**64 - 1]
    + [int(x) for x in _rng.integers(0, 2**63, 60)]
    + [int(x) for x in _rng.integers(0, 2**32, 30)]
)
KEYS = [None, 0, 1, 3, 5, 96, 98, 2**31, 2**32 - 1]


def _numpy_seed(entropy, key):
    return np.random.SeedSequence(entropy, spawn_key=() if key is None else (key,))


@pytest.mark.parametrize("key", KEYS)
def test_pool_and_states_are_numpys(key):
    for entropy in ENTROPIES:
        ref = _numpy_seed(entropy, key)
        mine = SmallSeed(entropy, () if key is None else (key,))
        assert mine.pool.dtype == np.uint32
        np.testing.assert_array_equal(mine.pool, ref.pool)
        for n_words in (1, 4, 7, 8):
            for dtype in (np.uint32, np.uint64):
                got = mine.generate_state(n_words, dtype)
                assert got.dtype == dtype
                np.testing.assert_array_equal(got, ref.generate_state(n_words, dtype))


@pytest.mark.parametrize("key", KEYS)
def test_generators_draw_numpys_numbers(key):
    for entropy in ENTROPIES:
        ref = np.random.default_rng(_numpy_seed(entropy, key))
        mine = seed_generator(entropy, key)
        np.testing.assert_array_equal(mine.random(5), ref.random(5))
        np.testing.assert_array_equal(mine.standard_normal(5), ref.standard_normal(5))
        assert int(mine.integers(0, 2**63)) == int(ref.integers(0, 2**63))


def test_a_scenario_seed_is_default_rngs():
    for seed in (0, 7, 2**32 + 3, 10**15):
        np.testing.assert_array_equal(
            seed_generator(seed).random(8), np.random.default_rng(seed).random(8)
        )


def test_seeds_beyond_the_fast_range_are_numpys_own():
    g = seed_generator(2**64 + 5, 2)
    assert isinstance(g.bit_generator.seed_seq, np.random.SeedSequence)
    ref = np.random.default_rng(np.random.SeedSequence(2**64 + 5, spawn_key=(2,)))
    np.testing.assert_array_equal(g.random(4), ref.random(4))
    with pytest.raises(ValueError):  # NumPy's own refusal of a negative entropy
        seed_generator(-1)


def test_spawned_children_are_numpys():
    mine = seed_generator(123456789, 4)
    ref = np.random.default_rng(np.random.SeedSequence(123456789, spawn_key=(4,)))
    for _ in range(2):  # the second spawn continues the numbering, as NumPy's does
        for a, b in zip(mine.spawn(3), ref.spawn(3), strict=True):
            np.testing.assert_array_equal(a.random(3), b.random(3))
    seq = mine.bit_generator.seed_seq
    assert (seq.entropy, seq.spawn_key, seq.n_children_spawned) == (123456789, (4,), 6)


def test_episode_streams_children_are_numpys():
    streams = EpisodeStreams(np.random.default_rng(11))
    for stream in range(8):
        ref = np.random.default_rng(np.random.SeedSequence(streams.entropy, spawn_key=(stream,)))
        np.testing.assert_array_equal(streams.generator(stream).random(6), ref.random(6))


def test_generate_state_refuses_other_types():
    with pytest.raises(TypeError, match="uint32 and uint64"):
        SmallSeed(5).generate_state(4, np.int64)


def test_a_state_written_by_its_caller_changes_no_later_state():
    seq = SmallSeed(99, (3,))
    first = seq.generate_state(4, np.uint64)
    first[:] = 0
    np.testing.assert_array_equal(
        seq.generate_state(4, np.uint64),
        np.random.SeedSequence(99, spawn_key=(3,)).generate_state(4, np.uint64),
    )


_PLAIN = """
import numpy as np
from deploy_env.seed_sequence import seed_generator
for e in (0, 5, 2**32 + 7, 2**63 - 1, 2**64 - 1):
    for k in (None, 0, 4, 2**32 - 1):
        seq = np.random.SeedSequence(e) if k is None else np.random.SeedSequence(e, spawn_key=(k,))
        assert np.array_equal(seed_generator(e, k).random(4), np.random.default_rng(seq).random(4))
print("same")
"""


def test_the_hash_run_as_plain_python_is_numpys_without_overflow_warnings():
    """With the kernels run as plain Python (``NUMBA_DISABLE_JIT=1``, as the assembly count
    runs them), warnings raised as errors: the same draws, no integer overflow on the way."""
    import os
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-W", "error", "-c", _PLAIN],
        env={**os.environ, "NUMBA_DISABLE_JIT": "1"},
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0 and done.stdout.strip() == "same", done.stderr[-2000:]
