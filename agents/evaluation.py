"""Run policies on scenario lists: the evaluation loop shared by train.py and the benchmark.

A *scenario* is a dict with a ``seed`` (the episode's random stream: turbulence samples and
anything the scenario leaves to the environment's randomization) and any of the reset
options of ``WingDeploy-v2`` (``wind``, ``launch_speed``, ``gust``, ``turbulence``,
``air_density``, ``spring_preload``, ``stiffness``).  An episode is a pure function of
(policy, scenario, environment arguments): the loop steps many episodes side by side in one
:class:`~deploy_env.envs.batch.DeploymentBatch`, and the result does not depend on how many.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from agents.policies.fixed_gamma import FixedGamma, check_gamma
from deploy_env.envs.batch import (
    FINAL_INFO_KEYS,
    DeploymentBatch,
    make_config,
    validate_options,
)
from deploy_env.envs.config import safety_steps
from deploy_env.envs.episodes import step_episodes
from deploy_env.seed_sequence import seed_generator

FINAL_KEYS = tuple(k for k in FINAL_INFO_KEYS if k not in ("scenario", "release_deg"))
"""The keys of the environment's final info that an episode record keeps first: all of the
env's ``FINAL_INFO_KEYS`` but the ``scenario`` and ``release_deg`` (which the record keeps
among the loop's keys, after ``length``)."""
EPISODE_KEYS = FINAL_KEYS + ("return", "length", "release_deg", "truncated", "gamma")
"""The keys of an episode record, in order (the benchmark's per-episode CSV columns):
:data:`FINAL_KEYS`, then ``return``, ``length`` (steps), ``release_deg`` and ``truncated`` from
the loop, and ``gamma`` (only the records of the oracle have it)."""


def scenario_options(scenario: dict) -> dict:
    """The reset options of a scenario (everything but its seed and bookkeeping keys)."""
    return {k: v for k, v in scenario.items() if k not in ("seed", "name", "gamma")}


def evaluate(
    policy,
    scenarios: Sequence[dict],
    env_kwargs: dict | None = None,
    *,
    slots: int = 64,
    deterministic: bool = True,
    parallel: bool = False,
) -> list[dict]:
    """Run one episode of ``policy`` per scenario; return one record per scenario, in order.

    ``parallel``: step the slots with the batch's prange kernel (the same records; see
    :func:`deploy_env.envs.batch.use_parallel_kernel` for when it pays).

    ``policy.predict(obs, state=, episode_start=, deterministic=)`` as in SB3.  A policy with
    ``begin_episode(slot, scenario)`` is told which scenario each slot starts.
    Records: the final info of the episode (FINAL_KEYS), ``return``, ``length`` (steps),
    ``release_deg`` (mean hinge angle at the first release of the transmission, -1 if never)
    and ``truncated``; the episodes end by the environments' own rules
    (:mod:`deploy_env.envs.episodes`, truncation at :func:`~deploy_env.envs.config.safety_steps`).
    """
    cfg = make_config(**(env_kwargs or {}))
    scenarios = list(scenarios)
    for k, s in enumerate(scenarios):
        if "seed" not in s:
            raise ValueError(f"scenario {k} has no 'seed'")
        validate_options(scenario_options(s), cfg)
    if not scenarios:
        return []
    n = max(1, min(int(slots), len(scenarios)))
    batch = DeploymentBatch(cfg, n, parallel=parallel)
    max_steps = safety_steps(cfg)
    records: list[dict | None] = [None] * len(scenarios)
    slot_item = np.full(n, -1, dtype=np.int64)
    returns = np.zeros(n)
    active = np.zeros(n, dtype=bool)
    episode_start = np.ones(n, dtype=bool)
    begin = getattr(policy, "begin_episode", None)
    next_item = 0

    def load(slot):
        nonlocal next_item
        if next_item >= len(scenarios):
            active[slot] = False
            return
        s = scenarios[next_item]
        batch.reset_one(
            slot, seed_generator(int(s["seed"])), validate_options(scenario_options(s), cfg)
        )
        slot_item[slot] = next_item
        returns[slot] = 0.0
        active[slot] = True
        episode_start[slot] = True
        if begin is not None:
            begin(slot, s)
        next_item += 1

    for slot in range(n):
        load(slot)
    state = None
    obs = batch.observe()
    while active.any():
        actions, state = policy.predict(
            obs, state=state, episode_start=episode_start.copy(), deterministic=deterministic
        )
        episode_start[:] = False
        a = np.asarray(actions).reshape(-1).astype(np.int64)
        if a.shape[0] != n:
            raise ValueError(f"policy returned {a.shape[0]} actions for {n} environments")
        step = step_episodes(batch, a, active, max_steps)
        obs = step.obs
        returns += step.reward
        for slot, end in step.final.items():
            records[slot_item[slot]] = {k: end[k] for k in FINAL_KEYS} | {
                "return": float(returns[slot]),
                "length": int(batch.steps[slot]),
                "release_deg": end["release_deg"],
                "truncated": bool(step.truncated[slot]),
            }
            load(slot)
        if len(step.ended):
            obs = batch.observe()  # the new episodes' first observations
    return records  # type: ignore[return-value]


def summarize(records: Sequence[dict]) -> dict:
    """Means over episodes (impulses as magnitudes) and the success count."""
    n = len(records)
    succ = [r for r in records if r["success"]]

    def mean(key, rs, f=float):
        vals = [f(r[key]) for r in rs]
        return float(np.mean(vals)) if vals else math.nan

    return {
        "episodes": n,
        "successes": len(succ),
        "success_rate": len(succ) / n if n else math.nan,
        "return": mean("return", records),
        "completion_time": mean("completion_time", succ),
        "lock_impulse": float(np.mean([abs(r["I_B"]) + abs(r["I_C"]) for r in succ]) / 2)
        if succ
        else math.nan,
        "transmission_impulse": mean("transmission_impulse", records),
        "peak_roll_deg": mean("peak_roll_deg", records),
    }


def comparison_row(label: str, records: Sequence[dict], reference=None, **boot) -> dict:
    """One row of a comparison table (records need only ``success`` and ``return``): success
    [Wilson 95 %], mean return and, against
    ``reference`` (records of the same scenarios), the paired per-scenario return difference
    [paired bootstrap, :func:`agents.stats.paired_difference_interval`; ``boot`` its options],
    the verdict, the probability of improvement, and the paired success difference with its
    interval alike."""
    from agents import stats

    x = np.array([r["return"] for r in records], dtype=float)
    n, wins = len(records), int(sum(bool(r["success"]) for r in records))
    out = {
        "policy": label,
        "episodes": n,
        "success_rate": wins / n if n else math.nan,
        "success_ci": list(stats.wilson_interval(wins, n)),
        "mean_return": float(x.mean()) if n else math.nan,
    }
    if reference is not None:
        y = np.array([r["return"] for r in reference], dtype=float)
        d, ci = stats.paired_difference_interval(x, y, **boot)
        poi = stats.probability_of_improvement(x[None, :], y[None, :])
        out |= {"delta_return": d, "delta_ci": list(ci), "verdict": stats.verdict(ci)}
        out["p_improvement"] = poi
        sx = np.array([float(r["success"]) for r in records])
        sy = np.array([float(r["success"]) for r in reference])
        ds, dsci = stats.paired_difference_interval(sx, sy, **boot)
        out |= {"delta_success": ds, "delta_success_ci": list(dsci)}
    return out


def fixed_gamma_policies(gammas) -> dict:
    return {f"fixed:{check_gamma(g):g}": FixedGamma(g) for g in gammas}
