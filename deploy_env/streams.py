"""The independent random streams of one episode, and the numbers of those that are not wind
components.

An episode draws one 63-bit entropy from its generator (the env's ``np_random``);
:meth:`EpisodeStreams.generator` ``(k)`` is a generator over child k of
``numpy.random.SeedSequence(entropy)``.  Every random part of the episode has its own child,
so adding a part (with the next free number) changes no other part's draws.  The numbers are
never reused or moved:

======  ====================================  ==========================================
child   stream                                declared in
======  ====================================  ==========================================
0-2     the wind components (mean wind,       ``deploy_env.wind.distribution``
        gust, turbulence parameters)          (``WindComponent.stream``)
3       the episode's Dryden samples          here (``STREAM_TURBULENCE_NOISE``)
4       the env's ``randomize`` draws         here, used by ``deploy_env.envs.streams``
5       the ``avionics`` sensor noise         here, used by ``deploy_env.envs.streams``
96-98   the training-scenario sources         ``agents.scenarios.seeds.EPISODE_STREAMS``
======  ====================================  ==========================================

This module is the floor under both the wind layer (which draws the components and the
turbulence samples) and the task layer (:mod:`deploy_env.envs.streams`, the env's own
streams): neither imports the other for them.  The wind-component registry refuses the
numbers of :data:`RESERVED_STREAMS`; ``tests/test_seeds.py`` checks that every number of the
table is taken once.
"""

from __future__ import annotations

import numpy as np

from deploy_env import seed_sequence

__all__ = [
    "EpisodeStreams",
    "STREAM_TURBULENCE_NOISE",
    "STREAM_RANDOMIZE",
    "STREAM_SENSOR_NOISE",
    "RESERVED_STREAMS",
]

STREAM_TURBULENCE_NOISE = 3  # the Dryden samples of the episode (deploy_env.wind.distribution)
STREAM_RANDOMIZE = 4  # the env's per-episode randomize draws (deploy_env.envs.batch)
STREAM_SENSOR_NOISE = 5  # the "avionics" observation's sensor noise (deploy_env.envs.batch)
RESERVED_STREAMS = {
    STREAM_TURBULENCE_NOISE: "turbulence noise",
    STREAM_RANDOMIZE: "randomize",
    STREAM_SENSOR_NOISE: "sensor noise",
}
"""The child streams that are not wind components: number -> what draws from it."""


class EpisodeStreams:
    """The independent random streams of one episode.

    One draw from ``rng`` (63 bits of entropy) per episode, whatever the components;
    :meth:`generator` ``(k)`` is a generator over child k of ``SeedSequence(entropy)``.
    """

    def __init__(self, rng: np.random.Generator):
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {rng!r}")
        self.entropy = int(rng.integers(0, 2**63))

    def generator(self, stream: int) -> np.random.Generator:
        # default_rng(SeedSequence(entropy, spawn_key=(stream,))), draw for draw
        return seed_sequence.seed_generator(self.entropy, int(stream))
