"""NumPy's ``SeedSequence`` for the small seeds of this package, computed in one compiled call.

Every reset makes one generator per random part of the episode (:mod:`deploy_env.streams`):
``Generator(PCG64(SeedSequence(entropy, spawn_key=(k,))))``.  NumPy builds that seed in
Python-level Cython (the entropy and the key split into 32-bit words, a lock, the state's
words), 18-32 us (timeit, quiet to loaded) of a reset's 110.  :func:`seed_generator` gives the
same generator, draw for draw, in 5-8 us: the seed's hash (NumPy's ``SeedSequence``
algorithm, after Melissa O'Neill's ``seed_seq_fe``: the entropy's words hash-mixed into a pool
of four 32-bit words, the state's words hashed out of the pool) runs compiled, and NumPy's own
``PCG64`` takes its state from the result.  It covers an entropy in [0, 2**64) and a spawn key
of at most one number in [0, 2**32): the episode's children and the scenario seeds; anything
else is handed to NumPy.

The generator's ``bit_generator.seed_seq`` is a :class:`SmallSeed`: it has the
``SeedSequence``'s ``entropy``, ``spawn_key``, ``pool_size``, ``pool`` and
``generate_state``, and its ``spawn`` gives NumPy's own children, so ``Generator.spawn``
works as before.  ``tests/test_seed_sequence.py`` compares pools, states and draws with
NumPy's for entropies across the whole range, the word boundaries included.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.random.bit_generator import ISpawnableSeedSequence

__all__ = ["SmallSeed", "seed_generator"]

POOL_SIZE = 4  # 32-bit words of a SeedSequence's pool (NumPy's default pool_size)
_WORD = 0xFFFFFFFF
_INIT_A = 0x43B0D7E5  # the entropy's hash-mix: initial constant and its multiplier
_MULT_A = 0x931E8875
_INIT_B = 0x8B51F9DD  # the state's hash-out of the pool: initial constant and its multiplier
_MULT_B = 0x58F38DED
_MIX_MULT_L = 0xCA01F9DD  # the mix of two pool words
_MIX_MULT_R = 0x4973F715
_XSHIFT = 16  # half a word

_ENTROPY_LIMIT = 2**64
_KEY_LIMIT = 2**32


@njit(cache=True, inline="always")
def _hashmix(value, h):
    """(the hash of one 32-bit word, the next hash constant); uint32 values held in int64,
    32-bit arithmetic as the low word of 64-bit products."""
    value ^= h
    h = (h * _MULT_A) & _WORD
    value = (value * h) & _WORD
    return value ^ (value >> _XSHIFT), h


@njit(cache=True, inline="always")
def _mix(x, y):
    """Two pool words mixed into one."""
    r = (_MIX_MULT_L * x - _MIX_MULT_R * y) & _WORD
    return r ^ (r >> _XSHIFT)


@njit(cache=True)
def _pool(words, n):
    """The pool of the first ``n`` entropy words (zero beyond them, up to the pool's size).
    (``int()`` of each word read: int64 compiled; run as plain Python (``NUMBA_DISABLE_JIT``),
    Python ints, whose products do not overflow.)"""
    pool = np.zeros(POOL_SIZE, np.int64)
    h = _INIT_A
    for i in range(POOL_SIZE):
        v, h = _hashmix(int(words[i]) if i < n else 0, h)
        pool[i] = v
    for src in range(POOL_SIZE):  # every pool word into every other
        for dst in range(POOL_SIZE):
            if src != dst:
                v, h = _hashmix(int(pool[src]), h)
                pool[dst] = _mix(int(pool[dst]), v)
    for src in range(POOL_SIZE, n):  # the words beyond the pool's size into every pool word
        for dst in range(POOL_SIZE):
            v, h = _hashmix(int(words[src]), h)
            pool[dst] = _mix(int(pool[dst]), v)
    return pool


@njit(cache=True)
def _state(pool, n_words):
    """``generate_state(n_words, np.uint32)`` of a pool."""
    out = np.empty(n_words, np.uint32)
    h = _INIT_B
    for i in range(n_words):
        v = int(pool[i % POOL_SIZE]) ^ h
        h = (h * _MULT_B) & _WORD
        v = (v * h) & _WORD
        out[i] = v ^ (v >> _XSHIFT)
    return out


@njit(cache=True)
def _seed(entropy_lo, entropy_hi, key, has_key):
    """(pool, the four uint64 words of a PCG64 seed) of an entropy given as its two 32-bit
    halves and a spawn key of zero or one word."""
    words = np.zeros(POOL_SIZE + 1, np.int64)
    words[0] = entropy_lo
    words[1] = entropy_hi  # 0 when the entropy has one word: the pool pads it with zeros
    n = POOL_SIZE
    if has_key:  # a key's words follow the entropy padded to the pool's size
        words[POOL_SIZE] = key
        n = POOL_SIZE + 1
    pool = _pool(words, n)
    return pool, _state(pool, 8).view(np.uint64)


class SmallSeed(ISpawnableSeedSequence):
    """``SeedSequence(entropy, spawn_key)`` of an entropy in [0, 2**64) and a key of at most
    one word, its pool computed by :func:`_seed`; ``spawn`` gives NumPy's own children."""

    pool_size = POOL_SIZE

    def __init__(self, entropy: int, spawn_key: tuple = ()):
        self.entropy = entropy
        self.spawn_key = spawn_key
        self.n_children_spawned = 0
        key = spawn_key[0] if spawn_key else 0
        self._pool, self._seed64 = _seed(entropy & _WORD, entropy >> 32, key, len(spawn_key))

    @property
    def pool(self) -> np.ndarray:
        """The four uint32 words of the pool, as ``SeedSequence.pool``."""
        return self._pool.astype(np.uint32)

    def generate_state(self, n_words, dtype=np.uint32):
        dtype = np.dtype(dtype)
        if dtype == np.uint64 and n_words == 4:
            return self._seed64.copy()  # PCG64's seed (a fresh array, as numpy's)
        if dtype == np.uint32:
            return _state(self._pool, int(n_words))
        if dtype == np.uint64:
            return _state(self._pool, 2 * int(n_words)).view(np.uint64)
        raise TypeError("SeedSequence only supports uint32 and uint64")

    def spawn(self, n_children):
        start = self.n_children_spawned
        self.n_children_spawned += n_children
        return [
            np.random.SeedSequence(self.entropy, spawn_key=(*self.spawn_key, i))
            for i in range(start, start + n_children)
        ]


def seed_generator(entropy: int, stream: int | None = None) -> np.random.Generator:
    """``np.random.default_rng(np.random.SeedSequence(entropy, spawn_key=(stream,)))``
    (no key when ``stream`` is None): the same generator, faster for small seeds."""
    key = () if stream is None else (stream,)
    if 0 <= entropy < _ENTROPY_LIMIT and (stream is None or 0 <= stream < _KEY_LIMIT):
        return np.random.Generator(np.random.PCG64(SmallSeed(entropy, key)))
    return np.random.default_rng(np.random.SeedSequence(entropy, spawn_key=key))
