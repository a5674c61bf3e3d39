"""A release-option policy: engaged from launch, one choice of the release angle, a latch.

The decision that matters on ``strong-v0`` is rare and must be timed exactly (about 5 % of the
winds need a release at 11-22 deg instead of about 105), which per-step exploration does not
find.  :class:`ReleaseOption` gives the policy that structure and still speaks the per-step
``Discrete(2)`` task of ``WingDeploy-v0`` through SB3's ``predict``:

1. control steps ``0 .. k - 1``: transmission engaged (action 1);
2. at step ``k`` (``k * control_dt`` after launch) it reads the observations of the steps in
   ``feature_steps`` (each <= k, concatenated), and a chooser maps them to an index into
   ``grid_deg``: the release angle gamma;
3. from step ``k`` on it releases (action 0) once the mean hinge angle (q9 + q10) / 2 reaches
   gamma, and the release latches to the end of the episode, as
   :class:`agents.policies.fixed_gamma.FixedGamma` does.

While the wings are still near the stowed position at step ``k`` (the mean angle below the
smallest gamma of the grid) the episode is the one of ``FixedGamma(gamma)``: the option policy
with a constant chooser is that policy.

``state`` (returned and accepted as a recurrent policy's, reset by ``episode_start`` or an
observation at t = 0) is a float array ``(n, 3 + len(feature_steps) * obs_dim)``: the step
count, the chosen gamma (nan until chosen), the latch, and the stored observations.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from deploy_env.envs.observation import OBS

GAMMA0_DEG = 120.0  # the hinge's full sweep; the hinge-angle observations are q / gamma0
OBS_Q9, OBS_Q10, OBS_TIME = OBS.HINGE_ANGLE_B, OBS.HINGE_ANGLE_C, OBS.TIME
_STEP, _GAMMA, _LATCH, _FEAT = 0, 1, 2, 3


def check_feature_steps(feature_steps) -> tuple[int, ...]:
    try:
        steps = tuple(int(s) for s in feature_steps)
    except (TypeError, ValueError):
        raise ValueError(
            f"feature_steps must be integers >= 0 (control steps), got {feature_steps!r}"
        ) from None
    if not steps or any(s < 0 for s in steps) or len(set(steps)) != len(steps):
        raise ValueError(
            f"feature_steps must be distinct integers >= 0 (control steps), got {feature_steps!r}"
        )
    return tuple(sorted(steps))


class MLPChooser:
    """``features -> index`` by an MLP (tanh hidden layers) in NumPy, on standardised inputs.

    ``weights``: a list of (W (in, out), b (out,)) pairs; ``mean`` / ``scale``: the input
    standardisation.  ``logits(x)`` gives the scores; the choice is their argmax."""

    def __init__(self, weights, mean, scale):
        self.weights = [(np.asarray(W, np.float64), np.asarray(b, np.float64)) for W, b in weights]
        self.mean = np.asarray(mean, np.float64)
        self.scale = np.asarray(scale, np.float64)

    def logits(self, features: np.ndarray) -> np.ndarray:
        h = (np.asarray(features, np.float64) - self.mean) / self.scale
        for i, (W, b) in enumerate(self.weights):
            h = h @ W + b
            if i < len(self.weights) - 1:
                h = np.tanh(h)
        return h

    def __call__(self, features: np.ndarray) -> np.ndarray:
        return np.argmax(self.logits(features), axis=1)

    def to_json(self) -> dict:
        return {
            "weights": [[W.tolist(), b.tolist()] for W, b in self.weights],
            "mean": self.mean.tolist(),
            "scale": self.scale.tolist(),
        }

    @classmethod
    def from_json(cls, d: dict) -> MLPChooser:
        return cls([(W, b) for W, b in d["weights"]], d["mean"], d["scale"])


class ConstantChooser:
    """Always the same index (the option policy is then FixedGamma(grid[index]))."""

    def __init__(self, index: int):
        self.index = int(index)

    def __call__(self, features: np.ndarray) -> np.ndarray:
        return np.full(np.asarray(features).shape[0], self.index, dtype=np.int64)


class ReleaseOption:
    """Engaged for ``k`` control steps, then a release angle from ``chooser``, then the latch.

    ``chooser(features (n, len(feature_steps) * obs_dim)) -> (n,)`` indices into
    ``grid_deg``; ``feature_steps`` default ``(k,)``.  SB3's ``predict`` for single ``(d,)``
    and vector ``(n, d)`` observations.
    """

    def __init__(self, chooser, grid_deg, k: int = 2, feature_steps=None, obs_dim: int = 13):
        if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 0:
            raise ValueError(f"k must be an integer >= 0 (control steps), got {k!r}")
        self.k = int(k)
        self.feature_steps = check_feature_steps((k,) if feature_steps is None else feature_steps)
        if self.feature_steps[-1] > self.k:
            raise ValueError(f"feature_steps must be <= k = {k}, got {self.feature_steps}")
        grid = np.asarray(grid_deg, dtype=np.float64).reshape(-1)
        if grid.size == 0 or not np.all(np.isfinite(grid)) or grid.min() < 0 or grid.max() > 180:
            raise ValueError(f"grid_deg must be gammas in [0, 180] deg, got {grid_deg!r}")
        self.grid_deg = grid
        self.chooser = chooser
        self.obs_dim = int(obs_dim)
        self._state = None

    @property
    def state_width(self) -> int:
        return _FEAT + len(self.feature_steps) * self.obs_dim

    def reset(self) -> None:
        self._state = None

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        obs2 = obs[None, :] if single else obs
        if obs2.ndim != 2 or obs2.shape[1] < max(self.obs_dim, OBS_TIME + 1):
            raise ValueError(
                f"observation must have shape ({self.obs_dim},) or (n, {self.obs_dim}), got {obs.shape}"
            )
        obs2 = obs2[:, : self.obs_dim]
        n = obs2.shape[0]
        st = self._initial_state(state, n)
        new = obs2[:, OBS_TIME] == 0.0
        if episode_start is not None:
            new |= np.asarray(episode_start, dtype=bool).reshape(n)
        st[new] = 0.0
        st[new, _GAMMA] = np.nan
        step = st[:, _STEP].astype(np.int64)
        for j, s in enumerate(self.feature_steps):
            at = step == s
            st[at, _FEAT + j * self.obs_dim : _FEAT + (j + 1) * self.obs_dim] = obs2[at]
        choose = (step == self.k) & np.isnan(st[:, _GAMMA])
        if choose.any():
            idx = np.asarray(self.chooser(st[choose, _FEAT:]), dtype=np.int64).reshape(-1)
            st[choose, _GAMMA] = self.grid_deg[idx]
        mean_deg = 0.5 * (obs2[:, OBS_Q9] + obs2[:, OBS_Q10]).astype(np.float64) * GAMMA0_DEG
        decided = ~np.isnan(st[:, _GAMMA])
        fire = decided & ((mean_deg >= st[:, _GAMMA]) | (st[:, _GAMMA] <= 0.0))
        st[fire, _LATCH] = 1.0
        action = np.where(st[:, _LATCH] > 0.5, 0, 1).astype(np.int64)
        st[:, _STEP] += 1.0
        self._state = st
        return (action[0] if single else action), st.copy()

    def _initial_state(self, state, n):
        if state is not None:
            s = np.asarray(state, dtype=np.float64)
            s = s.reshape(n, -1) if s.size == n * self.state_width else None
            if s is None:
                raise ValueError(f"state must have shape ({n}, {self.state_width})")
            return s.copy()
        if self._state is not None and self._state.shape[0] == n:
            return self._state.copy()
        st = np.zeros((n, self.state_width))
        st[:, _GAMMA] = np.nan
        return st

    # ---- files
    def save(self, path: str | Path) -> None:
        if not isinstance(self.chooser, MLPChooser | ConstantChooser):
            raise TypeError("only MLPChooser and ConstantChooser policies can be saved")
        chooser = (
            {"mlp": self.chooser.to_json()}
            if isinstance(self.chooser, MLPChooser)
            else {"constant": self.chooser.index}
        )
        data = {
            "kind": "release_option",
            "k": self.k,
            "feature_steps": list(self.feature_steps),
            "obs_dim": self.obs_dim,
            "grid_deg": self.grid_deg.tolist(),
            "chooser": chooser,
        }
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        tmp = p.with_name(f".{p.name}.tmp")
        tmp.write_text(json.dumps(data))
        tmp.replace(p)

    @classmethod
    def load(cls, path: str | Path) -> ReleaseOption:
        data = json.loads(Path(path).read_text())
        if data.get("kind") != "release_option":
            raise ValueError(f"{path} is not a release-option policy file")
        c = data["chooser"]
        chooser = MLPChooser.from_json(c["mlp"]) if "mlp" in c else ConstantChooser(c["constant"])
        return cls(chooser, data["grid_deg"], data["k"], data["feature_steps"], data["obs_dim"])
