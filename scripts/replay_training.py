"""train.py with the training deployments that failed replayed (an experiment of issue 13).

    REPLAY_FRACTION=0.3 REPLAY_BUFFER=500 \\
        python scripts/replay_training.py --seed 0 --out runs/v2x_replay/ppo_seed0 \\
        --threads 1 --no-final-eval

takes every train.py argument (and, with ``CORNER_WEIGHT`` set, the corner-weighted winds of
``scripts/corner_training.py`` under the replay).  It is a failure-driven form of prioritized
level replay (Jiang, Grefenstette & Rocktaeschel, "Prioritized Level Replay", ICML 2021): a
training deployment is fixed by the entropy of its
:class:`~deploy_env.wind.distribution.EpisodeStreams` (the wind, the gust, the turbulence, the
noise), so a deployment that failed can be run again exactly.  Each training reset draws its
fresh deployment as train.py does; then, with probability ``REPLAY_FRACTION`` and while the
buffer is not empty, it runs instead one of the buffer's deployments, picked uniformly.  The
buffer holds the entropies of the last ``REPLAY_BUFFER`` distinct training deployments that
failed (the oldest leaves first); a replayed one that then completes leaves it (the policy has
learned it; a fresh failure of the same winds would bring it back).  The replay decision and the
pick come from child 98 of the fresh deployment's own streams, so a run is as reproducible as
train.py's.  Validation and held-out scenarios are never replayed nor recorded: only the
training environment's batch is wrapped.

Why: a PPO seed's best checkpoint fails 12-37 of the 1000 ``random-v2`` test scenarios, and the
saves the others find there are closed-loop holds timed to a few 5-ms steps (README, "What the
last saves take").  On-policy PPO meets each such deployment once; replaying it lets the
policy's exploration try the same deployment many times, which is what a precisely timed save
needs to be found.  The experiment changes which deployments the policy trains on, not the
task, hence a script.
"""

from __future__ import annotations

import os
from collections import OrderedDict

from agents.cliutil import fraction_variable
from agents.scenarios.seeds import EPISODE_STREAMS
from deploy_env.envs import batch as batch_module
from deploy_env.wind.distribution import EpisodeStreams

REPLAY_STREAM = EPISODE_STREAMS["replay"]  # 98: a child no wind component or env part uses


def _fraction(text: str) -> float:
    return fraction_variable("REPLAY_FRACTION", text)


def _size(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise SystemExit(f"REPLAY_BUFFER must be an integer >= 1, got {text!r}")
    return value


class FailureReplay:
    """The replay of a training batch: its buffer of failed deployments and the entropy and
    origin (fresh or replayed) of each slot's current deployment."""

    def __init__(self, fraction: float, size: int):
        self.fraction = float(fraction)
        self.size = int(size)
        self.buffer: OrderedDict[int, None] = OrderedDict()  # entropies, oldest first
        self.entropy: dict[int, int] = {}
        self.replayed: dict[int, bool] = {}
        self.counts = {"fresh": 0, "replayed": 0, "added": 0, "learned": 0}

    def choose(self, streams: EpisodeStreams) -> tuple[int, bool]:
        """The entropy to run for a fresh draw ``streams`` and whether it is a replay."""
        g = streams.generator(REPLAY_STREAM)
        if self.buffer and g.random() < self.fraction:
            keys = list(self.buffer)
            return keys[int(g.integers(len(keys)))], True
        return streams.entropy, False

    def record(self, slot: int, success: bool) -> None:
        """The end of slot ``slot``'s deployment (one reset before the wrap is not known)."""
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


class _Pending:
    """The replay of the batch whose reset is running (None outside a training reset)."""

    replay: FailureReplay | None = None
    slot: int = -1


_PENDING = _Pending()


class ReplayStreams(EpisodeStreams):
    """``EpisodeStreams`` that, inside a wrapped batch's reset, may run a failed deployment
    again (its entropy replaced); anywhere else exactly ``EpisodeStreams``."""

    def __init__(self, rng):
        super().__init__(rng)
        replay = _PENDING.replay
        if replay is not None:
            self.entropy, replayed = replay.choose(self)
            replay.entropy[_PENDING.slot] = self.entropy
            replay.replayed[_PENDING.slot] = replayed


def wrap_batch(batch, replay: FailureReplay) -> None:
    """Replay into ``batch`` (a training batch): its resets draw through the replay and its
    ends are recorded.  The class-level ``EpisodeStreams`` of the batch module must be
    :class:`ReplayStreams` (:func:`install`)."""
    reset_one, final_info = batch.reset_one, batch.final_info

    def replaying_reset(i, rng, options):
        _PENDING.replay, _PENDING.slot = replay, int(i)
        try:
            reset_one(i, rng, options)
        finally:
            _PENDING.replay, _PENDING.slot = None, -1

    def recording_final_info(i, success, failure_code):
        replay.record(int(i), bool(success))
        return final_info(i, success, failure_code)

    batch.reset_one = replaying_reset
    batch.final_info = recording_final_info


def install(fraction: float, size: int) -> list[FailureReplay]:
    """Patch train.py's training environment to replay failures; returns the list that each
    training batch's :class:`FailureReplay` is appended to."""
    import agents.training.run as run

    batch_module.EpisodeStreams = ReplayStreams
    made = []
    make_train_env = run.make_train_env

    def replaying_train_env(*args, **kwargs):
        base, venv = make_train_env(*args, **kwargs)
        replay = FailureReplay(fraction, size)
        wrap_batch(base.batch, replay)
        made.append(replay)
        return base, venv

    run.make_train_env = replaying_train_env
    return made


def main() -> None:
    fraction = _fraction(os.environ.get("REPLAY_FRACTION", "0.3"))
    size = _size(os.environ.get("REPLAY_BUFFER", "500"))
    if "CORNER_WEIGHT" in os.environ:
        import corner_training

        corner_training.install()
    made = install(fraction, size)
    from agents.training import main as train_main

    train_main()
    for replay in made:
        print(f"replay: {replay.counts}, buffer {len(replay.buffer)}")


if __name__ == "__main__":
    main()
