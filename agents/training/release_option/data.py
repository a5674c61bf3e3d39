"""Scenario pools and cached gamma sweeps for training the release-option policy.

Seeds (the training pools ``release-option-*`` of :data:`agents.scenarios.seeds.TRAINING_POOLS`:
all below ``agents.scenarios.TRAINING_SEED_LIMIT`` = 1e9, disjoint from each other, from
train.py's 0 .. 1e8 + 4096, from the distillation's pool and from the benchmark's 2e9 + k):

* ``train``: ``STRONG_WIND`` (backwind +-18, sidewind +-25 m/s), seeds 4e8 + k, plus the corner
  where an early release matters (``STRONG_CORNER``: backwind 0..18, |sidewind| 17..25 m/s)
  with seeds 4.5e8 + k (positive sidewind) and 4.6e8 + k (negative);
* ``train-random``: the default ``WindDistribution`` (``WingDeploy-v2``'s winds: backwind +-15,
  sidewind +-18 m/s), 1500 draws, seeds 4.7e8 + k;
* ``val``: ``STRONG_WIND``, seeds 4.8e8 + k (model selection and the best constant gamma; until
  issue 27 on 6e8 + k, the seeds of the distillation pool's corner part);
* ``val-random``: the default ``WindDistribution``, 1000 draws, seeds 7e8 + k (model selection
  for ``random-v2``).

A sweep (:func:`sweep`) runs ``FixedGamma(g)`` for every g of a grid on every scenario
(``agents.evaluation.GammaSweep``) and records the return and success of each, and the
observations of control steps 0 .. ``KMAX`` (engaged: the same for every g > 0 whose angle is
not yet reached).  Sweeps are the expensive part (121 gammas x N episodes, about 2.6 ms an
episode on one core); they are cached as ``.npz`` under ``runs/release_option/cache/``
(git-ignored), keyed by the scenarios' digest, the grid, the environment arguments and
:func:`model_fingerprint` (the model's parameters and source).
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np

from agents.evaluation import evaluate, scenario_options
from agents.policies.fixed_gamma import GammaSweep
from agents.scenarios import STRONG_WIND, TRAINING_SEED_LIMIT, scenario_digest
from agents.scenarios.corners import STRONG_CORNER
from agents.scenarios.seeds import pool_base
from deploy_env.envs.batch import DeploymentBatch, make_config, validate_options
from deploy_env.envs.config import safety_steps
from deploy_env.envs.episodes import step_episodes
from deploy_env.seed_sequence import seed_generator
from deploy_env.wind.distribution import WindDistribution

KMAX = 6
GRID_DEG = np.arange(1.0, 121.0)  # the option's choices: 1, 2, ..., 120 deg
FULL_GRID_DEG = np.arange(0.0, 121.0)  # the best-constant grid (1 deg over [0, 120])
CACHE_DIR = Path("runs") / "release_option" / "cache"
CORNER_SEED0 = pool_base("release-option-corner-pos")  # the corner draws' seeds start here
CORNER_POS = STRONG_CORNER.side(+1)  # backwind (0, 18), sidewind (17, 25) m/s
CORNER_NEG = STRONG_CORNER.side(-1)  # backwind (0, 18), sidewind (-25, -17) m/s
POOLS = {
    # name: [(distribution, first seed, count), ...]
    "train": [(STRONG_WIND, pool_base("release-option-train"), 1200),
              (CORNER_POS, pool_base("release-option-corner-pos"), 300),
              (CORNER_NEG, pool_base("release-option-corner-neg"), 300)],
    "train-random": [(WindDistribution(), pool_base("release-option-train-random"), 1500)],
    "val": [(STRONG_WIND, pool_base("release-option-val"), 1000)],
    "val-random": [(WindDistribution(), pool_base("release-option-val-random"), 1000)],
}  # fmt: skip


def sampled(distribution: WindDistribution, seed0: int, count: int) -> list[dict]:
    """``count`` scenarios, seed ``seed0 + j``, wind ``distribution.sample(rng(seed))``."""
    if not (0 <= seed0 and seed0 + count <= TRAINING_SEED_LIMIT):
        raise ValueError(f"seeds must lie in [0, {TRAINING_SEED_LIMIT}), got {seed0}+{count}")
    out = []
    for j in range(count):
        s = distribution.sample(np.random.default_rng(seed0 + j))
        out.append(
            {"seed": seed0 + j, "wind": [float(v) for v in s["wind"]], "gust": None,
             "turbulence": None}
        )  # fmt: skip
    return out


def pool(name: str, limit: int | None = None) -> list[dict]:
    """The scenarios of pool ``name`` (``limit``: the first of each part, for quick runs)."""
    if name not in POOLS:
        raise ValueError(f"pool must be one of {list(POOLS)}, got {name!r}")
    out = []
    for dist, seed0, count in POOLS[name]:
        out += sampled(dist, seed0, count if limit is None else min(count, limit))
    return out


def is_corner(scenarios) -> np.ndarray:
    """Scenarios in the corner of the training pool (``STRONG_CORNER``'s inner edges: backwind
    >= 0, |sidewind| >= 17 m/s)."""
    return STRONG_CORNER.beyond_inner_edges([s["wind"] for s in scenarios])


def early_observations(scenarios, env_kwargs=None, kmax: int = KMAX) -> np.ndarray:
    """Observations (n, kmax + 1, dim) at control steps 0 .. kmax, transmission engaged."""
    cfg = make_config(**(env_kwargs or {}))
    n = len(scenarios)
    out = np.zeros((n, kmax + 1, cfg.obs_dim), dtype=np.float32)
    batch = DeploymentBatch(cfg, max(n, 1))
    for i, s in enumerate(scenarios):
        opts = validate_options(scenario_options(s), cfg)
        batch.reset_one(i, seed_generator(int(s["seed"])), opts)
    active = np.ones(batch.n, dtype=bool)
    out[:, 0] = batch.observe()[:n]
    engaged = np.ones(batch.n, dtype=np.int64)
    for j in range(1, kmax + 1):
        step = step_episodes(batch, engaged, active, safety_steps(cfg), end_info=False)
        if step.done[:n].any():
            raise RuntimeError(f"an episode ended within {kmax} engaged steps")
        out[:, j] = step.obs[:n]
    return out


def model_fingerprint(env_kwargs=None) -> str:
    """A digest of the task's configuration (parameters, rewards, limits) and of the source of
    the physics, wind and batch modules: a cached sweep of another model is never reused."""
    import deploy_env

    root = Path(deploy_env.__file__).resolve().parent
    h = hashlib.sha256(repr(make_config(**(env_kwargs or {}))).encode())
    for f in [*sorted((root / "physics").glob("*.py")), *sorted((root / "wind").glob("*.py"))]:
        h.update(f.read_bytes())
    h.update((root / "envs" / "batch.py").read_bytes())
    return h.hexdigest()[:16]


def _key(scenarios, grid, env_kwargs) -> str:
    text = json.dumps(
        [scenario_digest(scenarios), [float(g) for g in grid], env_kwargs or {}, KMAX,
         model_fingerprint(env_kwargs)],
        sort_keys=True,
    )  # fmt: skip
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def sweep(
    scenarios, grid=FULL_GRID_DEG, env_kwargs=None, *, name="sweep", cache_dir=CACHE_DIR,
    chunk: int = 100, verbose: bool = True,
) -> dict:  # fmt: skip
    """Returns and successes of ``FixedGamma(g)`` for g in ``grid`` on every scenario, and the
    early observations: ``{"grid", "returns" (n, G), "success" (n, G), "obs" (n, KMAX+1, d)}``.
    Cached (also chunk by chunk, so an interrupted sweep resumes)."""
    grid = np.asarray(grid, dtype=np.float64)
    key = _key(scenarios, grid, env_kwargs)
    path = Path(cache_dir) / f"{name}-{key}.npz"
    if path.is_file():
        with np.load(path) as z:
            return {k: z[k] for k in z.files}
    path.parent.mkdir(parents=True, exist_ok=True)
    R = np.zeros((len(scenarios), grid.size))
    S = np.zeros((len(scenarios), grid.size), dtype=bool)
    t0 = time.time()
    for c0 in range(0, len(scenarios), chunk):
        part = scenarios[c0 : c0 + chunk]
        cpath = path.with_name(f".{path.stem}-{c0}.npz")
        if cpath.is_file():
            with np.load(cpath) as z:
                r, s = z["returns"], z["success"]
        else:
            items = [dict(sc, gamma=float(g)) for sc in part for g in grid]
            recs = evaluate(GammaSweep(), items, env_kwargs, slots=256)
            r = np.array([x["return"] for x in recs]).reshape(len(part), grid.size)
            s = np.array([x["success"] for x in recs], dtype=bool).reshape(len(part), grid.size)
            np.savez(cpath, returns=r, success=s)
        R[c0 : c0 + len(part)], S[c0 : c0 + len(part)] = r, s
        if verbose:
            done = c0 + len(part)
            print(
                f"  {name}: {done}/{len(scenarios)} scenarios, {time.time() - t0:.0f} s", flush=True
            )
    data = {
        "grid": grid,
        "returns": R,
        "success": S,
        "obs": early_observations(scenarios, env_kwargs),
    }
    tmp = path.with_name(f".{path.stem}.tmp.npz")
    np.savez(tmp, **data)
    tmp.replace(path)
    for c0 in range(0, len(scenarios), chunk):
        path.with_name(f".{path.stem}-{c0}.npz").unlink(missing_ok=True)
    return data


def main(argv=None) -> None:
    from deploy_env.cli import Parser

    ap = Parser(
        prog="python -m agents.training.release_option.data",
        description="fill the sweep caches of the training pools",
    )
    ap.add_argument("pools", nargs="*", default=list(POOLS))
    args = ap.parse_args(argv)
    for name in args.pools:
        t = time.time()
        d = sweep(pool(name), name=name)
        print(f"{name}: {d['returns'].shape} in {time.time() - t:.0f} s", flush=True)


if __name__ == "__main__":
    main()
