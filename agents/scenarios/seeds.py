"""The seed ranges of every scenario stream, declared once: training, validation, evaluation and
each shipped set draw from disjoint ranges (``tests/test_seeds.py`` asserts it), and so do the
pools inside the training range (:data:`TRAINING_POOLS`); the child streams the training-scenario
sources draw from are numbered here too (:data:`EPISODE_STREAMS`).

A scenario's ``seed`` is the seed of the episode's random stream: an environment reset with
that seed and no options draws the very same scenario (its wind from
``WindDistribution.sample(np.random.default_rng(seed))``) and, for a gusty set, the same
turbulence samples.  So disjoint seed ranges mean that no training episode, no validation
episode (model selection, the best constant's choice) and no test episode share a stream.

=========================  =============================  ==========================================
range                      seeds                          used by
=========================  =============================  ==========================================
``training``               [0, 1e9)                       the pools of :data:`TRAINING_POOLS`
``evaluation``             [1.000e9, 1.010e9)             train.py's held-out final comparison
``validation-random-v2``   [1.130e9, 1.140e9)             train.py's model selection, the best
                                                          constant for random-v2 / sidewind-sweep
``validation-strong-v2``   [1.140e9, 1.150e9)             the best constant for strong-v2
``validation-gusty-v2``    [1.150e9, 1.160e9)             the best constant for gusty-v2
``validation-note-v2``     [1.160e9, 1.170e9)             the best constant for note-v2
``random-v2``              [2.140e9, 2.150e9)             benchmark test set
``strong-v2``              [2.150e9, 2.160e9)             benchmark test set
``gusty-v2``               [2.160e9, 2.170e9)             benchmark test set
``note-v2``                [2.170e9, 2.180e9)             benchmark test set
``sidewind-sweep``         [2.130e9, 2.140e9)             benchmark sweep (v1)
``user``                   [3e9, 4e9)                     default seeds of user files' scenarios
=========================  =============================  ==========================================

Retired, and reused by no range (``RETIRED``): the v0 sets (seeds 2e9 + k, shared by
random/strong/gusty and by train.py's validation) and the v1 sets (validation 1.10e9-1.13e9,
test 2.10e9-2.13e9; the v1 default winds).

The pools inside ``training`` (:data:`TRAINING_POOLS`, pairwise disjoint; a pool's seeds are
``first + k``):

===============================  ================  ============================================
pool                             seeds             used by
===============================  ================  ============================================
``train.py``                     [0, 1e8 + 4096)   train.py's (and tune.py's) sub-environments:
                                                   ``--seed`` + i (``--seed`` <= 1e8, i <
                                                   ``--n-envs`` <= 4096); later resets continue
                                                   those streams
``wind-rule``                    [3.0e8, 3.1e8)    ``experiments/wind_rule.py``'s fitting set
``release-option-train``         [4.0e8, 4.1e8)    the release option's ``train`` pool
                                                   (``STRONG_WIND``)
``release-option-corner-pos``    [4.5e8, 4.6e8)    its corner draws, sidewind > 0
``release-option-corner-neg``    [4.6e8, 4.7e8)    its corner draws, sidewind < 0
``release-option-train-random``  [4.7e8, 4.8e8)    its ``train-random`` pool (default winds)
``release-option-val``           [4.8e8, 4.9e8)    its ``val`` pool (``STRONG_WIND``); until
                                                   issue 27 on 6e8 + k, the seeds of the
                                                   distillation's corner part
``distill-plain``                [5e8, 6e8)        the distillation pool's plain part
``distill-corner``               [6e8, 7e8)        the distillation pool's corner part
``release-option-val-random``    [7.0e8, 7.1e8)    the release option's ``val-random`` pool
===============================  ================  ============================================

The small fixed seeds of the tools (``scripts/bench_*.py``, ``soak.py``: 0 .. 7) are one
reset each, not scenario pools; they lie in ``train.py``'s pool.
"""

from __future__ import annotations

from deploy_env import checks

BLOCK = 10_000_000  # seeds per scenario set: up to 1e7 scenarios each

SEED_RANGES: dict[str, tuple[int, int]] = {
    "training": (0, 1_000_000_000),
    "evaluation": (1_000_000_000, 1_000_000_000 + BLOCK),
    "validation-random-v2": (1_130_000_000, 1_130_000_000 + BLOCK),
    "validation-strong-v2": (1_140_000_000, 1_140_000_000 + BLOCK),
    "validation-gusty-v2": (1_150_000_000, 1_150_000_000 + BLOCK),
    "validation-note-v2": (1_160_000_000, 1_160_000_000 + BLOCK),
    "random-v2": (2_140_000_000, 2_140_000_000 + BLOCK),
    "strong-v2": (2_150_000_000, 2_150_000_000 + BLOCK),
    "gusty-v2": (2_160_000_000, 2_160_000_000 + BLOCK),
    "note-v2": (2_170_000_000, 2_170_000_000 + BLOCK),
    "sidewind-sweep": (2_130_000_000, 2_130_000_000 + BLOCK),
    "user": (3_000_000_000, 4_000_000_000),
}
"""name -> [first, end) of its seeds."""

RETIRED: dict[str, tuple[int, int]] = {
    "v0 sets": (2_000_000_000, 2_000_000_000 + BLOCK),
    "v1 validation sets": (1_100_000_000, 1_130_000_000),
    "v1 test sets": (2_100_000_000, 2_130_000_000),
}
"""Seed ranges of retired sets: no range in ``SEED_RANGES`` may overlap them."""

TRAINING_SEED_LIMIT = SEED_RANGES["training"][1]
MAX_TRAIN_SEED = 10**8  # train.py --seed; its sub-environments use seed .. seed + n_envs - 1
MAX_TRAIN_ENVS = 4096  # train.py --n-envs

POOL_BLOCK = 10_000_000  # seeds of a pool of the training range, unless it says otherwise
TRAINING_POOLS: dict[str, tuple[int, int]] = {
    name: (first, first + size)
    for name, first, size in (
        ("train.py", 0, MAX_TRAIN_SEED + MAX_TRAIN_ENVS),
        ("wind-rule", 300_000_000, POOL_BLOCK),
        ("release-option-train", 400_000_000, POOL_BLOCK),
        ("release-option-corner-pos", 450_000_000, POOL_BLOCK),
        ("release-option-corner-neg", 460_000_000, POOL_BLOCK),
        ("release-option-train-random", 470_000_000, POOL_BLOCK),
        ("release-option-val", 480_000_000, POOL_BLOCK),
        ("distill-plain", 500_000_000, 100_000_000),
        ("distill-corner", 600_000_000, 100_000_000),
        ("release-option-val-random", 700_000_000, POOL_BLOCK),
    )
}
"""name -> [first, end) of a pool's seeds, each inside the ``training`` range."""

EPISODE_STREAMS: dict[str, int] = {"pool": 96, "corner": 97, "replay": 98}
"""The child streams of an episode's :class:`~deploy_env.streams.EpisodeStreams` that the
training-scenario sources (:mod:`agents.training.sources`) draw from: which pool scenario, the
corner mixture's choice and redraw, the failure replay's choice.  No wind component and no
stream of :data:`deploy_env.streams.RESERVED_STREAMS` has these numbers (tests/test_seeds.py)."""


def seed_base(name: str) -> int:
    """The first seed of the range ``name``."""
    return SEED_RANGES[name][0]


def seeds(name: str, count: int) -> list[int]:
    """The first ``count`` seeds of the range ``name`` (ValueError if it has fewer)."""
    lo, hi = SEED_RANGES[name]
    n = checks.integer(f"number of {name} scenarios", count, 0, hi - lo)
    return list(range(lo, lo + n))


def pool_base(name: str) -> int:
    """The first seed of the training pool ``name`` (:data:`TRAINING_POOLS`)."""
    return TRAINING_POOLS[name][0]


def pool_size(name: str) -> int:
    """How many seeds the training pool ``name`` holds."""
    lo, hi = TRAINING_POOLS[name]
    return hi - lo


def range_of(seed: int) -> str | None:
    """The name of the range holding ``seed`` (None if none does)."""
    for name, (lo, hi) in SEED_RANGES.items():
        if lo <= seed < hi:
            return name
    return None


def check_training_seed(seed) -> int:
    """``seed`` if a training environment may use it (in [0, 1e9)), else a ValueError: the
    seeds above are the validation, evaluation and benchmark scenarios'."""
    s = checks.integer("training seed", seed)
    if not 0 <= s < TRAINING_SEED_LIMIT:
        raise ValueError(
            f"training seeds must lie in [0, {TRAINING_SEED_LIMIT}) (seeds from "
            f"{TRAINING_SEED_LIMIT} up are reserved for validation, evaluation and benchmark "
            f"scenarios), got {seed!r}"
        )
    return s
