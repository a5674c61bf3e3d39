"""train.py with more training weight in a wind corner (an experiment of issue 13; README,
"What was tried": ahead of the defaults, not separable on `random-v2`).

    CORNER_WEIGHT=0.3 CORNER_BACKWIND=0,15 CORNER_SIDEWIND=16.5,18 \\
        python -m experiments.corner_training --seed 0 --out runs/v2x_cornerB/ppo_seed0 \\
        --threads 1 --no-final-eval

takes every train.py argument.  A fraction ``CORNER_WEIGHT`` of the *training* episodes has
its mean wind redrawn in the corner: backwind uniform in ``CORNER_BACKWIND`` and sidewind of
magnitude uniform in ``CORNER_SIDEWIND`` (m/s; default :data:`agents.scenarios.corners.CORNER`),
its side chosen at random (the mirror-invariant policy sees both sides alike anyway).  The
training environment's scenario source is :class:`agents.training.sources.CornerMixture`, whose
redraw uses the ``corner`` stream of the episode's own streams, so a run is as reproducible as
train.py's.  Validation and held-out scenarios are drawn from the variant's own distribution,
as in train.py, and scored on the task's winds.

Why: each PPO seed's best checkpoint fails 12-37 of the 1000 ``random-v2`` test scenarios,
nearly all at ``|sidewind|`` 17.2-17.9 m/s with backwinds of 4-14 m/s, where the default
winds put 1 in 77 training episodes (the default corner weight 0.3 puts 1 in 9).  The
experiment, not the environment, changes the distribution (the task's winds stay those of
``WingDeploy-v2``), hence a training source rather than a ``WindDistribution`` option.  The
corner's ranges are checked against the wind distribution's own bounds (``WindDistribution``).
"""

from __future__ import annotations

import os

import numpy as np

from agents.scenarios.corners import CORNER, WindCorner
from agents.training.sources import CornerMixture
from deploy_env.cli import fraction_variable
from deploy_env.envs.sources import DISTRIBUTION


def _pair(name: str, default: str) -> tuple[float, float]:
    text = os.environ.get(name, default)
    try:
        lo, hi = (float(x) for x in text.split(","))
    except ValueError:
        raise SystemExit(f"{name} must be 'lo,hi' (two numbers, m/s), got {text!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
        raise SystemExit(f"{name} must be 'lo,hi' with finite lo <= hi, got {text!r}")
    return lo, hi


def _weight(text: str) -> float:
    return fraction_variable("CORNER_WEIGHT", text)


def check_corner(backwind, sidewind) -> WindCorner:
    """The corner, or SystemExit unless it lies inside what a ``WindDistribution`` accepts
    (the sidewind range being of magnitudes, >= 0)."""
    if sidewind[0] < 0.0:
        raise SystemExit(f"CORNER_SIDEWIND is a magnitude range, lo >= 0, got {sidewind}")
    try:
        return WindCorner(backwind=backwind, sidewind=sidewind)
    except ValueError as e:
        raise SystemExit(f"CORNER_BACKWIND / CORNER_SIDEWIND: {e}") from None


def source_from_environment(inner=DISTRIBUTION) -> CornerMixture:
    """The corner mixture of the environment's ``CORNER_*`` variables over ``inner``."""
    weight = _weight(os.environ.get("CORNER_WEIGHT", "0.3"))
    backwind = _pair("CORNER_BACKWIND", "{:g},{:g}".format(*CORNER.backwind))  # "0,15"
    sidewind = _pair("CORNER_SIDEWIND", "{:g},{:g}".format(*CORNER.sidewind))  # "16.5,18"
    return CornerMixture(weight, check_corner(backwind, sidewind), inner)


def main(argv=None) -> None:
    source = source_from_environment()
    from agents.training import main as train_main

    train_main(argv, source=source)


if __name__ == "__main__":
    main()
