"""Where each episode's scenario comes from: the environment's scenario source.

A reset of deployment ``slot`` asks the batch's source for the episode's random streams and its
wind scenario (``{"wind", "gust", "turbulence"}``, as :meth:`WindDistribution.sample` gives
it); the reset's options (``wind``, ``gust``, ... pinned by the caller) then apply on top, as
always.  At the episode's end (:meth:`DeploymentBatch.final_info`) the source is told whether
the deployment succeeded.

* :class:`ScenarioSource` (the default, :data:`DISTRIBUTION`): the environment's own wind
  distribution (the variant's), drawn from fresh :class:`EpisodeStreams` of the
  sub-environment's generator: exactly what every environment did before sources existed.
* Other sources are small subclasses that override :meth:`ScenarioSource.streams` (which
  deployment runs: e.g. a replayed one), :meth:`ScenarioSource.scenario` (its winds: e.g. a
  mixture with a corner of the wind square) and :meth:`ScenarioSource.episode_end` (what the
  source learns from the outcome).  A source that makes random choices draws them from a child
  stream of its own (``stream``), so the wind components' draws stay as they were.  The
  training sources (corner mixture, failure replay, fixed pool) are in
  :mod:`agents.training.sources`, their streams declared in :mod:`agents.scenarios.seeds`.

Give one to an environment as ``source=`` (:class:`~deploy_env.envs.wing_deploy.WingDeployEnv`,
the vector environments); a source with state (a replay buffer) serves one batch.
"""

from __future__ import annotations

import numpy as np

from deploy_env.envs.config import TaskConfig
from deploy_env.envs.streams import EpisodeStreams

__all__ = ["ScenarioSource", "DISTRIBUTION", "check_source"]


class ScenarioSource:
    """The environment's own wind distribution; the base of every scenario source.

    ``name``: what the source is called; ``stream``: the child stream of the episode's
    :class:`EpisodeStreams` it draws its own choices from (None: it makes none).
    """

    name = "distribution"
    stream: int | None = None

    def streams(self, slot: int, rng: np.random.Generator) -> EpisodeStreams:
        """The random streams of deployment ``slot``'s new episode (one draw from ``rng``)."""
        return EpisodeStreams(rng)

    def scenario(self, slot: int, streams: EpisodeStreams, config: TaskConfig) -> dict:
        """The episode's wind scenario: ``config.wind.sample(streams)``, the environment's own
        distribution."""
        return config.wind.sample(streams)

    def episode(self, slot: int, rng: np.random.Generator, config: TaskConfig):
        """(streams, wind scenario) of deployment ``slot``'s new episode."""
        streams = self.streams(slot, rng)
        return streams, self.scenario(slot, streams, config)

    def episode_end(self, slot: int, success: bool) -> None:
        """Deployment ``slot``'s episode ended (success or not); nothing for the default."""

    def describe(self) -> dict:
        """What the source is, as plain JSON data (train.py records it in a run's config.json,
        and ``--resume`` checks it): its ``name`` and the parameters that define it."""
        return {"name": self.name}


DISTRIBUTION = ScenarioSource()
"""The default source: the environment's own wind distribution."""


def check_source(source) -> ScenarioSource:
    """``source`` (None: :data:`DISTRIBUTION`) if it is a :class:`ScenarioSource`."""
    if source is None:
        return DISTRIBUTION
    if not isinstance(source, ScenarioSource):
        raise ValueError(
            f"source must be None or a deploy_env.envs.sources.ScenarioSource, got {source!r}"
        )
    return source
