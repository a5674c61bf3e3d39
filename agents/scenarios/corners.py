"""The wind corners: where in the mean-wind square the hard deployments are, declared once.

A corner is a backwind range and a sidewind *magnitude* range (either side: the policies are
mirror-invariant, so a corner holds both of its sides).  Two are used, with other bounds
because they are the corners of two other wind distributions:

=================  ================  =======================  =================================
corner             backwind (m/s)    abs(sidewind) (m/s)      used by
=================  ================  =======================  =================================
``CORNER``         [0, 15]           [16.5, 18]               the corner mixture of the training
                                                              sources (``CornerMixture``, the
                                                              corner-training experiment's
                                                              default), the distillation pool's
                                                              corner part (one side)
``STRONG_CORNER``  [0, 18]           [17, 25]                 the release option's training
                                                              pool (both sides) and its
                                                              ``is_corner``
=================  ================  =======================  =================================

Why two: ``CORNER`` is the edge of ``WingDeploy-v2``'s winds (backwind +-15, sidewind +-18
m/s) that holds nearly every failure of the trained PPO seeds (``|sidewind|`` 17.2-17.9 m/s with
backwinds of 4-14 m/s; 1 in 77 training episodes there); ``STRONG_CORNER`` is the edge of
``STRONG_WIND`` (backwind +-18, sidewind +-25 m/s) where an early release matters
(``experiments/wind_rule.py``'s two-gamma rule), the task the release option was first trained
for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from deploy_env.wind.distribution import WindDistribution

__all__ = ["WindCorner", "CORNER", "STRONG_CORNER"]


@dataclass(frozen=True)
class WindCorner:
    """Backwind uniform in ``backwind`` and a sidewind of magnitude in ``sidewind`` (m/s)."""

    backwind: tuple[float, float]
    sidewind: tuple[float, float]  # magnitudes: 0 <= lo <= hi

    def __post_init__(self):
        lo, hi = (float(v) for v in self.sidewind)
        if not 0.0 <= lo:
            raise ValueError(
                f"a corner's sidewind is a magnitude range, lo >= 0, got {self.sidewind}"
            )
        # the distribution's own checks (finite, lo <= hi, within its bounds)
        dist = WindDistribution(backwind=self.backwind, sidewind=(-hi, hi))
        object.__setattr__(self, "backwind", dist.backwind)
        object.__setattr__(self, "sidewind", (lo, hi))

    def side(self, sign: int = 1) -> WindDistribution:
        """The corner's one side as a ``WindDistribution``: sidewind in (lo, hi) for ``sign``
        > 0, in (-hi, -lo) otherwise."""
        lo, hi = self.sidewind
        sidewind = (lo, hi) if sign > 0 else (-hi, -lo)
        return WindDistribution(backwind=self.backwind, sidewind=sidewind)

    def redraw(self, wind, rng: np.random.Generator) -> np.ndarray:
        """``wind`` (north, east, down) with its north and east redrawn in the corner from
        ``rng``: backwind uniform, then the side (+ with probability 1/2), then the magnitude."""
        w = np.array(wind, dtype=float)
        w[0] = rng.uniform(*self.backwind)
        w[1] = (1.0 if rng.random() >= 0.5 else -1.0) * rng.uniform(*self.sidewind)
        return w

    def beyond_inner_edges(self, winds) -> np.ndarray:
        """For each row (north, east, down) of ``winds`` (n, 3): backwind >= the corner's
        lowest and |sidewind| >= its lowest magnitude (the corner's two inner edges; open
        outward, to the distribution's own bounds)."""
        w = np.asarray(winds, dtype=np.float64)
        return (w[:, 0] >= self.backwind[0]) & (np.abs(w[:, 1]) >= self.sidewind[0])


CORNER = WindCorner(backwind=(0.0, 15.0), sidewind=(16.5, 18.0))
"""The failure corner of the default task's winds (``WingDeploy-v2``)."""

STRONG_CORNER = WindCorner(backwind=(0.0, 18.0), sidewind=(17.0, 25.0))
"""The early-release corner of ``STRONG_WIND`` (the release option's training pool)."""
