"""Policies of ``WingDeploy-v2`` behind one interface (:class:`Policy`, SB3's ``predict``).

The plain policies (an observation in, an action out):

* :mod:`~agents.policies.fixed_gamma`: the note's open-loop policy (engaged, released at gamma)
  and its vectorized sweep over gammas;
* :mod:`~agents.policies.learned`: SB3 / sb3-contrib models loaded from a training run
  (:mod:`~agents.policies.mirror`: their mirror-invariant network and normalization);
* :mod:`~agents.policies.release_option`: engaged from launch, one learned choice of the
  release angle, a latch (trained by :mod:`agents.training.release_option`).

The search policies (:mod:`~agents.policies.search`) choose by running episodes with the
evaluation loop, knowing the scenario: :mod:`~agents.policies.search.oracle`, the best gamma per
scenario (the open-loop ceiling) and the best *constant* gamma chosen on a validation set, with
the one tie-break rule; :mod:`~agents.policies.search.planner`, the clairvoyant planner.
"""

from agents.policies.base import Policy
from agents.policies.fixed_gamma import GAMMA0_DEG, FixedGamma, GammaSweep, check_gamma, gamma_grid

__all__ = ["Policy", "FixedGamma", "GammaSweep", "check_gamma", "gamma_grid", "GAMMA0_DEG"]
