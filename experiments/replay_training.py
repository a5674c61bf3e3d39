"""train.py with the training deployments that failed replayed (an experiment of issue 13).

    REPLAY_FRACTION=0.3 REPLAY_BUFFER=500 \\
        python -m experiments.replay_training --seed 0 --out runs/v2x_replay/ppo_seed0 \\
        --threads 1 --no-final-eval

takes every train.py argument (and, with ``CORNER_WEIGHT`` set, the corner-weighted winds of
``experiments/corner_training.py`` under the replay).  It is a failure-driven form of prioritized
level replay (Jiang, Grefenstette & Rocktaeschel, "Prioritized Level Replay", ICML 2021): the
training environment's scenario source is :class:`agents.training.sources.FailureReplay`.  A
training deployment is fixed by the entropy of its
:class:`~deploy_env.streams.EpisodeStreams` (the wind, the gust, the turbulence, the noise), so
a deployment that failed can be run again exactly.  Each training reset draws its fresh
deployment as train.py does; then, with probability ``REPLAY_FRACTION`` and while the buffer is
not empty, it runs instead one of the buffer's deployments, picked uniformly.  The buffer holds
the entropies of the last ``REPLAY_BUFFER`` distinct training deployments that failed (the
oldest leaves first); a replayed one that then completes leaves it (the policy has learned it;
a fresh failure of the same winds would bring it back).  The replay decision and the pick come
from the ``replay`` stream of the fresh deployment's own streams, so a run is as reproducible
as train.py's.  Validation and held-out scenarios are never replayed nor recorded: only the
training environment has the source.

Why: a PPO seed's best checkpoint fails 12-37 of the 1000 ``random-v2`` test scenarios, and the
saves the others find there are closed-loop holds timed to a few 5-ms steps (README, "What the
last saves take").  On-policy PPO meets each such deployment once; replaying it lets the
policy's exploration try the same deployment many times, which is what a precisely timed save
needs to be found.  The experiment changes which deployments the policy trains on, not the
task, hence a training source.
"""

from __future__ import annotations

import os

from agents.training.sources import FailureReplay
from deploy_env.cli import fraction_variable
from deploy_env.envs.sources import DISTRIBUTION
from experiments.corner_training import source_from_environment as corner_source_from_environment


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


def source_from_environment() -> FailureReplay:
    """The replay of the environment's ``REPLAY_*`` variables, over the corner mixture of the
    ``CORNER_*`` ones if ``CORNER_WEIGHT`` is set."""
    fraction = _fraction(os.environ.get("REPLAY_FRACTION", "0.3"))
    size = _size(os.environ.get("REPLAY_BUFFER", "500"))
    inner = DISTRIBUTION
    if "CORNER_WEIGHT" in os.environ:
        inner = corner_source_from_environment()
    return FailureReplay(fraction, size, inner)


def main(argv=None) -> None:
    replay = source_from_environment()
    from agents.training import main as train_main

    train_main(argv, source=replay)
    print(f"replay: {replay.counts}, buffer {len(replay.buffer)}")


if __name__ == "__main__":
    main()
