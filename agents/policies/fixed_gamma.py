"""The note's open-loop policies: fixed gamma, and the per-scenario oracle over gamma.

:class:`FixedGamma` (note Eq. 4): the transmission is engaged from launch and released when
q9 = q10 = gamma; gamma = 0 is the unsynchronized deployment, gamma >= gamma0 = 120 deg the
fully synchronized one.  It speaks SB3's ``predict`` so that ``evaluate_policy`` and the
benchmark treat it like a learned model, for single and vector observations.

Resolution in the environment: the policy acts at control instants (every ``control_dt`` =
5 ms), so it releases at the first instant at or after the mean hinge angle reaches gamma.
Measured on 200 default-distribution scenarios (``agents.evaluation.evaluate``, record
``release_deg``), the release lands past gamma by 0.5 deg on average (max 1.2) at gamma = 10,
1.5 (max 3.6) at 45, 2.3 (max 5.2) at 70 and 2.5 (max 6.1) at 90 deg: the resolution is the
hinge sweep of one control interval.  The physics layer's angle-triggered release
(``deploy_env.Schedule.fixed_gamma``) is exact and serves the note's figures.
"""

from __future__ import annotations

import numpy as np

from deploy_env import checks
from deploy_env.envs.observation import OBS, SENSOR_ROWS
from deploy_env.physics.params import AircraftParams

GAMMA0_DEG = float(AircraftParams().gamma0_deg)  # the lock angle that scales the hinge angles
# what the open-loop policies read, by name from the observation table (envs/observation.py)
OBS_Q9, OBS_Q10 = OBS.HINGE_ANGLE_B, OBS.HINGE_ANGLE_C
OBS_LOCK_B, OBS_LOCK_C, OBS_TIME = OBS.LOCKED_B, OBS.LOCKED_C, OBS.TIME
SENSOR_DIM = len(SENSOR_ROWS)


def mean_hinge_deg(obs, gamma0_deg: float = GAMMA0_DEG) -> np.ndarray:
    """The mean hinge angle (deg) of each row of a 2-d observation array, as the note's rule
    reads it (the observation holds q / gamma0; the sum in float64)."""
    o = np.asarray(obs, dtype=np.float64)
    return 0.5 * (o[:, OBS_Q9] + o[:, OBS_Q10]) * gamma0_deg


def gamma_reached(mean_deg, gamma_deg):
    """The rule's release condition (note Eq. 4): the mean hinge angle has reached gamma, or
    gamma <= 0 (released from launch).  Scalars or arrays."""
    return (mean_deg >= gamma_deg) | (gamma_deg <= 0.0)


def check_gamma(gamma_deg) -> float:
    """``gamma_deg`` as a float in [0, 180] deg (a number: not a string, not a bool)."""
    return checks.number("gamma_deg", gamma_deg, 0.0, 180.0, unit="deg")


class FixedGamma:
    """Engaged from launch, released once the mean hinge angle reaches ``gamma_deg``.

    Works on the sensor observation of ``WingDeploy-v2`` (hinge angles are q / gamma0).  The
    release latches: once released, the transmission stays released to the end of the
    episode, even if a wing is pushed back below gamma (the note's policy).  The latch is
    reset by ``episode_start`` (as passed by SB3's ``evaluate_policy``) or by an observation
    at t = 0.  ``state`` (returned and accepted like a recurrent policy's) carries the latch.
    """

    def __init__(self, gamma_deg: float, gamma0_deg: float = GAMMA0_DEG):
        self.gamma_deg = check_gamma(gamma_deg)
        self.gamma0_deg = float(gamma0_deg)
        self._released = None

    def __repr__(self) -> str:
        return f"FixedGamma({self.gamma_deg:g})"

    def reset(self) -> None:
        self._released = None

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs2 = obs[None, :] if single else obs
        if obs2.ndim != 2 or obs2.shape[1] < SENSOR_DIM:
            raise ValueError(
                f"observation must have shape ({SENSOR_DIM}+,) or (n, {SENSOR_DIM}+) "
                f"(WingDeploy-v2 sensors), got {obs.shape}"
            )
        n = obs2.shape[0]
        released = self._latch(state, n)
        new_episode = obs2[:, OBS_TIME] == 0.0
        if episode_start is not None:
            new_episode = new_episode | np.asarray(episode_start, dtype=bool).reshape(n)
        released[new_episode] = False
        released |= gamma_reached(mean_hinge_deg(obs2, self.gamma0_deg), self.gamma_deg)
        action = np.where(released, 0, 1).astype(np.int64)
        self._released = released
        out_state = released.copy()
        return (action[0] if single else action), out_state

    def _latch(self, state, n):
        if state is not None:
            s = np.asarray(state, dtype=bool).reshape(-1)
            if s.shape[0] != n:
                raise ValueError(f"state must hold {n} latch flags, got {s.shape[0]}")
            return s.copy()
        if self._released is not None and self._released.shape[0] == n:
            return self._released.copy()
        return np.zeros(n, dtype=bool)


def gamma_grid(step_deg: float = 1.0, gamma0_deg: float = GAMMA0_DEG) -> np.ndarray:
    """Candidate gammas 0, step, ..., gamma0 (deg): 121 values at the default 1 deg."""
    step = checks.number("step_deg", step_deg, 0.0, gamma0_deg, lo_open=True, unit="deg")
    n = int(round(gamma0_deg / step))
    return np.linspace(0.0, n * step, n + 1)


class GammaSweep:
    """FixedGamma with a different gamma in each slot (``scenario['gamma']``), vectorized:
    the candidates of the oracle and of the best-constant search run side by side.  Same rule
    and latch as :class:`FixedGamma`."""

    def __init__(self):
        self._gamma = np.zeros(0)

    def begin_episode(self, slot, scenario):
        if slot >= self._gamma.shape[0]:
            self._gamma = np.concatenate([self._gamma, np.zeros(slot + 1 - self._gamma.shape[0])])
        self._gamma[slot] = check_gamma(scenario["gamma"])

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float64)
        n = obs.shape[0]
        gamma = self._gamma[:n]
        released = (
            np.zeros(n, dtype=bool) if state is None else np.asarray(state, dtype=bool).copy()
        )
        new = obs[:, OBS_TIME] == 0.0
        if episode_start is not None:
            new |= np.asarray(episode_start, dtype=bool)
        released[new] = False
        released |= gamma_reached(mean_hinge_deg(obs), gamma)
        return np.where(released, 0, 1).astype(np.int64), released
