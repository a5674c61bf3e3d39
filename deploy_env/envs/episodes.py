"""The episode loop: one control step of a batch's deployments, then truncation and end info.

Every consumer of a :class:`~deploy_env.envs.batch.DeploymentBatch` steps it through this
module, so an episode ends, truncates and reports alike everywhere:

==================================  =========================================================
caller                              uses
==================================  =========================================================
``WingDeployEnv.step``              :func:`step_first_episode` (deployment 0, Python scalars)
``WingDeployVectorEnv.step``        :func:`step_episodes`
``WingDeploySB3VecEnv.step_wait``   :func:`step_episodes`
``agents.evaluation.evaluate``      :func:`step_episodes`, its records from :attr:`EpisodeStep.final`
the planner, the release option     :func:`step_episodes` (the planner's branches without end
                                    info)
==================================  =========================================================

``tests/test_layout.py`` checks that nothing else steps a batch.

The rules, written once here:

* *terminated*: the task's end (both wings locked, a failure, or the deadline: the env ends
  every episode itself, :func:`~deploy_env.envs.reward.reward_and_end`);
* *truncated*: an active deployment that did not terminate and has taken ``max_steps`` steps
  (the safety net :func:`~deploy_env.envs.config.safety_steps`, ``max_episode_steps`` of the
  environments; the deadline ends every episode first);
* *end info*: the batch's :meth:`~deploy_env.envs.batch.DeploymentBatch.final_info` of every
  deployment that ended (keys ``FINAL_INFO_KEYS``, the release included: ``release_deg``, the
  mean hinge angle at the first release of the transmission, recorded by the integrator's
  metrics); building it tells the scenario source that the episode ended.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["EpisodeStep", "step_episodes", "step_first_episode"]


class EpisodeStep(NamedTuple):
    """One control step of a batch: arrays over its N deployments (inactive ones: 0/False)."""

    obs: np.ndarray
    """(N, dim) float32: the observations after the step."""
    reward: np.ndarray
    """(N,) float64."""
    terminated: np.ndarray
    """(N,) bool: the task ended (success, failure or the deadline)."""
    truncated: np.ndarray
    """(N,) bool: the safety net of ``max_steps`` steps ended an episode that did not
    terminate."""
    ended: np.ndarray
    """The indices of the deployments that terminated or were truncated, in order."""
    final: dict
    """Index -> end info (``FINAL_INFO_KEYS``) of each deployment in :attr:`ended`."""

    @property
    def done(self) -> np.ndarray:
        """(N,) bool: terminated or truncated."""
        return self.terminated | self.truncated


def step_episodes(
    batch, actions: np.ndarray, active: np.ndarray, max_steps: int, *, end_info: bool = True
) -> EpisodeStep:
    """Step the ``active`` deployments of ``batch`` with ``actions`` (N,) int64 (one compiled
    call); end the ones that terminate or reach ``max_steps`` steps, with their end info
    (``end_info=False``: none, ``final`` empty; the planner's look-ahead branches, which are
    not episodes, and whose source is not told)."""
    obs, reward, terminated, success, failure = batch.step(actions, active)
    truncated = active & ~terminated & (batch.steps >= max_steps)
    ended = np.flatnonzero(terminated | truncated)
    final = (
        {int(i): batch.final_info(int(i), bool(success[i]), int(failure[i])) for i in ended}
        if end_info
        else {}
    )
    return EpisodeStep(obs, reward, terminated, truncated, ended, final)


def step_first_episode(batch, actions: np.ndarray, active: np.ndarray, max_steps: int):
    """:func:`step_episodes` for deployment 0 alone, in Python scalars (the single env's
    step, without the arrays' cost): (obs (dim,) float32, reward, terminated, truncated, info),
    the info the step info with the end info on top when the episode ended."""
    obs, reward, terminated, success, failure, info = batch.step_first(actions, active)
    truncated = not terminated and int(batch.steps[0]) >= max_steps
    if terminated or truncated:
        info.update(batch.final_info(0, success, failure))
    return obs, reward, terminated, truncated, info
