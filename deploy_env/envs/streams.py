"""The environment's random streams of an episode: where the task layer takes them from.

A reset draws one :class:`EpisodeStreams` from the sub-environment's generator; the wind's
components and turbulence samples draw from their children (:mod:`deploy_env.wind`), the env
from two of its own:

* ``STREAM_RANDOMIZE`` (4): the ``randomize`` draws (launch speed, air density, spring preload,
  stiffness), one uniform each, in ``RANDOMIZE_DEFAULTS`` order;
* ``STREAM_SENSOR_NOISE`` (5): the ``avionics`` observation's sensor noise of every step.

The numbers are declared with every other child stream in :mod:`deploy_env.streams` (the
floor under the wind and the task layers, so that the wind's component registry can refuse
them without importing the environment); this module is the task layer's name for them.
"""

from __future__ import annotations

from deploy_env.streams import STREAM_RANDOMIZE, STREAM_SENSOR_NOISE, EpisodeStreams

__all__ = ["EpisodeStreams", "STREAM_RANDOMIZE", "STREAM_SENSOR_NOISE"]
