"""train.py with more training weight in a wind corner (an experiment of issue 13; README,
"What was tried": ahead of the defaults, not separable on `random-v2`).

    CORNER_WEIGHT=0.3 CORNER_BACKWIND=0,15 CORNER_SIDEWIND=16.5,18 \\
        python scripts/corner_training.py --seed 0 --out runs/v2x_cornerB/ppo_seed0 \\
        --threads 1 --no-final-eval

takes every train.py argument.  A fraction ``CORNER_WEIGHT`` of the *training* episodes has
its mean wind redrawn in the corner: backwind uniform in ``CORNER_BACKWIND`` and sidewind of
magnitude uniform in ``CORNER_SIDEWIND`` (m/s), its side chosen at random (the mirror-invariant
policy sees both sides alike anyway).  The redraw uses a stream of the episode's own
:class:`~deploy_env.wind.distribution.EpisodeStreams` (child 97, which no wind component uses),
so a run is as reproducible as train.py's.  Validation and held-out scenarios are drawn from
the variant's own distribution, as in train.py, and scored on the task's winds.

Why: each PPO seed's best checkpoint fails 12-37 of the 1000 ``random-v2`` test scenarios,
nearly all at ``|sidewind|`` 17.2-17.9 m/s with backwinds of 4-14 m/s, where the default
winds put 1 in 77 training episodes (the default corner weight 0.3 puts 1 in 9).  The
experiment, not the environment, changes the distribution (the task's winds stay those of
``WingDeploy-v2``), hence a script rather than a ``WindDistribution`` option.  The corner's
ranges are checked against the wind distribution's own bounds (``WindDistribution``).
"""

from __future__ import annotations

import os

import numpy as np

from agents.cliutil import fraction_variable
from agents.scenarios.corners import CORNER, WindCorner
from agents.scenarios.seeds import EPISODE_STREAMS
from deploy_env.wind import distribution as wind_distribution
from deploy_env.wind.distribution import EpisodeStreams

CORNER_STREAM = EPISODE_STREAMS["corner"]  # 97: a child no wind component or env part uses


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


def corner_sampler(weight: float, backwind, sidewind):
    """A ``WindDistribution.sample`` that redraws the mean wind of a fraction ``weight`` of the
    episodes in the corner (backwind in ``backwind``, sidewind magnitude in ``sidewind``)."""
    plain = wind_distribution.WindDistribution.sample
    state = {"on": True}
    corner = WindCorner(backwind=backwind, sidewind=sidewind)

    def sample(self, rng):
        streams = rng if isinstance(rng, EpisodeStreams) else EpisodeStreams(rng)
        out = plain(self, streams)
        if state["on"]:
            g = streams.generator(CORNER_STREAM)
            if g.random() < weight:
                out["wind"] = corner.redraw(out["wind"], g)
        return out

    return sample, state


def install() -> None:
    """Patch the wind's sampling and train.py's scenario sets with the corner of the
    environment's ``CORNER_*`` variables (validation and held-out: the task's own winds)."""
    weight = _weight(os.environ.get("CORNER_WEIGHT", "0.3"))
    backwind = _pair("CORNER_BACKWIND", "{:g},{:g}".format(*CORNER.backwind))  # "0,15"
    sidewind = _pair("CORNER_SIDEWIND", "{:g},{:g}".format(*CORNER.sidewind))  # "16.5,18"
    check_corner(backwind, sidewind)
    sample, state = corner_sampler(weight, backwind, sidewind)
    wind_distribution.WindDistribution.sample = sample

    import agents.training.run as run

    scenarios = run.sampled_scenarios

    def task_scenarios(*args, **kwargs):  # validation / held-out: the task's own winds
        state["on"] = False
        try:
            return scenarios(*args, **kwargs)
        finally:
            state["on"] = True

    run.sampled_scenarios = task_scenarios


def main() -> None:
    install()
    from agents.training import main as train_main

    train_main()


if __name__ == "__main__":
    main()
