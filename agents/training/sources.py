"""Training-scenario sources: where each training episode's scenario comes from.

train.py's training environment draws its episodes from a
:class:`~deploy_env.envs.sources.ScenarioSource` (``agents.training.main(argv, source=...)``,
:func:`agents.training.run.make_train_env`); validation and the held-out comparison never use
one (their scenarios are the variant's, from their own seed ranges).  Each source is a small
declared object with its own child stream of the episode's
:class:`~deploy_env.streams.EpisodeStreams` (:data:`agents.scenarios.seeds.EPISODE_STREAMS`), so
the wind components' draws, and so a run with the source switched off, stay as they were:

======================  =================  ====================================================
source                  stream             each training episode
======================  =================  ====================================================
``DISTRIBUTION``        none               the variant's own wind distribution (the default;
                                           :mod:`deploy_env.envs.sources`)
:class:`CornerMixture`  ``corner`` (97)    as the inner source, then with probability
                                           ``weight`` its mean wind redrawn in a wind corner
                                           (:mod:`agents.scenarios.corners`)
:class:`FailureReplay`  ``replay`` (98)    a fresh deployment of the inner source, or with
                                           probability ``fraction`` one that failed before,
                                           run again exactly (its streams' entropy)
:class:`FixedPool`      ``pool`` (96)      one scenario of a fixed list (e.g. the
                                           distillation's pool), run as the evaluation runs it
======================  =================  ====================================================

A new source: a subclass of ``ScenarioSource`` overriding ``streams`` (which deployment),
``scenario`` (its winds) and/or ``episode_end`` (what it learns from the outcome), a stream
number added to ``EPISODE_STREAMS``, and its row in :data:`SOURCES` (``tests/test_sources.py``
checks each declared stream and that the default source leaves every draw as it was).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections import OrderedDict

import numpy as np

from agents.scenarios.corners import CORNER, WindCorner
from agents.scenarios.seeds import EPISODE_STREAMS
from deploy_env import checks
from deploy_env.envs.config import TaskConfig, validate_options
from deploy_env.envs.sources import DISTRIBUTION, ScenarioSource
from deploy_env.envs.streams import EpisodeStreams
from deploy_env.seed_sequence import seed_generator

__all__ = ["CornerMixture", "FailureReplay", "FixedPool", "SOURCES"]


class CornerMixture(ScenarioSource):
    """The inner source's scenario (default: the variant's distribution), and with probability
    ``weight`` its mean wind redrawn in ``corner`` (:meth:`WindCorner.redraw`); the choice and
    the redraw come from the episode's ``corner`` stream, the gust and turbulence stay."""

    name = "corner"
    stream = EPISODE_STREAMS["corner"]

    def __init__(self, weight: float, corner: WindCorner = CORNER, inner=DISTRIBUTION):
        self.weight = checks.number("corner weight", weight, 0.0, 1.0)
        if not isinstance(corner, WindCorner):
            raise ValueError(
                f"corner must be an agents.scenarios.corners.WindCorner, got {corner!r}"
            )
        self.corner = corner
        self.inner = inner

    def streams(self, slot, rng):
        return self.inner.streams(slot, rng)

    def scenario(self, slot, streams, config):
        out = self.inner.scenario(slot, streams, config)
        g = streams.generator(self.stream)
        if g.random() < self.weight:
            out["wind"] = self.corner.redraw(out["wind"], g)
        return out

    def episode_end(self, slot, success):
        self.inner.episode_end(slot, success)

    def describe(self):
        corner = dataclasses.asdict(self.corner)
        return {"name": self.name, "weight": self.weight, "corner": corner} | _inner(self)


class FailureReplay(ScenarioSource):
    """Failure-driven prioritized level replay (Jiang, Grefenstette & Rocktaeschel, ICML 2021).

    A deployment is fixed by the entropy of its :class:`EpisodeStreams` (the wind, the gust, the
    turbulence, the noise).  Each episode draws its fresh deployment from the inner source;
    then, with probability ``fraction`` and while the buffer is not empty, it runs instead one of
    the buffer's deployments, picked uniformly (both choices from the fresh deployment's
    ``replay`` stream).  The buffer holds the entropies of the last ``size`` distinct
    deployments that failed (the oldest leaves first); a replayed one that then completes leaves
    it.  ``counts``: fresh and replayed episodes ended, failures added, replays learned.
    """

    name = "replay"
    stream = EPISODE_STREAMS["replay"]

    def __init__(self, fraction: float, size: int, inner=DISTRIBUTION):
        self.fraction = checks.number("replay fraction", fraction, 0.0, 1.0)
        self.size = checks.integer("replay buffer size", size, 1)
        self.inner = inner
        self.buffer: OrderedDict[int, None] = OrderedDict()  # entropies, oldest first
        self.entropy: dict[int, int] = {}
        self.replayed: dict[int, bool] = {}
        self.counts = {"fresh": 0, "replayed": 0, "added": 0, "learned": 0}

    def choose(self, streams: EpisodeStreams) -> tuple[int, bool]:
        """The entropy to run for a fresh draw ``streams`` and whether it is a replay."""
        g = streams.generator(self.stream)
        if self.buffer and g.random() < self.fraction:
            keys = list(self.buffer)
            return keys[int(g.integers(len(keys)))], True
        return streams.entropy, False

    def streams(self, slot, rng):
        streams = self.inner.streams(slot, rng)
        streams.entropy, replayed = self.choose(streams)
        self.entropy[int(slot)] = streams.entropy
        self.replayed[int(slot)] = replayed
        return streams

    def scenario(self, slot, streams, config):
        return self.inner.scenario(slot, streams, config)

    def episode_end(self, slot, success):
        self.record(int(slot), bool(success))
        self.inner.episode_end(slot, success)

    def describe(self):
        return {"name": self.name, "fraction": self.fraction, "size": self.size} | _inner(self)

    def record(self, slot: int, success: bool) -> None:
        """The end of slot ``slot``'s deployment (a slot this source never started: ignored)."""
        if slot not in self.entropy:
            return
        entropy, replayed = self.entropy[slot], self.replayed[slot]
        self.counts["replayed" if replayed else "fresh"] += 1
        if success:
            if replayed and entropy in self.buffer:
                del self.buffer[entropy]
                self.counts["learned"] += 1
            return
        if entropy in self.buffer:
            self.buffer.move_to_end(entropy)
            return
        self.buffer[entropy] = None
        self.counts["added"] += 1
        while len(self.buffer) > self.size:
            self.buffer.popitem(last=False)


WIND_KEYS = ("wind", "gust", "turbulence")


class FixedPool(ScenarioSource):
    """Each episode one scenario of ``scenarios`` (``{"seed", "wind"[, "gust", "turbulence"]}``
    dicts, e.g. :func:`agents.training.distill.pool_scenarios`), picked uniformly from the
    fresh episode's ``pool`` stream and run exactly as :func:`agents.evaluation.evaluate` runs
    it: the streams of its seed, its winds pinned (the environment's other arguments apply)."""

    name = "pool"
    stream = EPISODE_STREAMS["pool"]

    def __init__(self, scenarios):
        scenarios = list(scenarios)
        if not scenarios:
            raise ValueError("a fixed pool needs at least one scenario")
        for j, s in enumerate(scenarios):
            if not isinstance(s, dict) or "seed" not in s or "wind" not in s:
                raise ValueError(f"pool scenario {j} must be a dict with a seed and a wind")
            extra = sorted(set(s) - {"seed", *WIND_KEYS})
            if extra:
                raise ValueError(f"pool scenario {j}: only the winds are pinned, got {extra}")
            checks.integer(f"pool scenario {j} seed", s["seed"], 0)
        self.scenarios = scenarios
        self.current: dict[int, int] = {}

    def streams(self, slot, rng):
        j = int(EpisodeStreams(rng).generator(self.stream).integers(len(self.scenarios)))
        self.current[int(slot)] = j
        return EpisodeStreams(seed_generator(int(self.scenarios[j]["seed"])))

    def scenario(self, slot, streams, config: TaskConfig):
        s = self.scenarios[self.current[int(slot)]]
        out = config.wind.sample(streams)
        out.update(validate_options({k: s[k] for k in WIND_KEYS if k in s}, config))
        return out

    def describe(self):
        text = json.dumps(self.scenarios, sort_keys=True, default=_plain)
        digest = hashlib.sha256(text.encode()).hexdigest()[:16]
        return {"name": self.name, "scenarios": len(self.scenarios), "digest": digest}


def _plain(value):
    return np.asarray(value).tolist()


def _inner(source) -> dict:
    """The inner source's description, where it is not the default distribution."""
    return {} if source.inner is DISTRIBUTION else {"inner": source.inner.describe()}


SOURCES: dict[str, type[ScenarioSource] | ScenarioSource] = {
    "distribution": DISTRIBUTION,
    "corner": CornerMixture,
    "replay": FailureReplay,
    "pool": FixedPool,
}
"""Every training-scenario source: name -> the default instance or the class."""
