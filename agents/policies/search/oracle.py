"""The open-loop family's two references, from one sweep over gamma.

* :func:`gamma_sweep`: every scenario run under every gamma of a grid (side by side, one
  :class:`~agents.policies.fixed_gamma.GammaSweep`): a ``(gammas, scenarios)`` table of records.
* :func:`evaluate_oracle`: per scenario, the best gamma of the grid chosen *knowing the
  scenario*: the ceiling of the open-loop family (not a policy an aircraft can fly).
* :func:`best_constant`: the best *constant* gamma of the 1-deg grid over [0, 120] (121 values)
  chosen on a *validation* set: the honest baseline, then evaluated on the test set as a
  :class:`~agents.policies.fixed_gamma.FixedGamma`.

One tie-break rule everywhere (:func:`best_index`): the highest mean return; among equal
returns the smaller gamma (the less synchronized deployment).  The oracle applies it per
scenario, the best constant to the mean over the validation set, the benchmark to the fixed
gammas it lists, its plots per scenario.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agents.evaluation import evaluate, summarize
from agents.policies.fixed_gamma import GammaSweep, gamma_grid

CONSTANT_STEP_DEG = 1.0  # the best constant's grid: 0, 1, ..., 120 deg (121 values)
TIE_BREAK = "highest mean return; ties: the smaller gamma"


def best_index(returns, gammas) -> int:
    """Index of the highest return; among equal returns, that of the smallest gamma."""
    r = np.asarray(returns, dtype=float)
    g = np.asarray(gammas, dtype=float)
    if r.shape != g.shape or r.ndim != 1 or r.size == 0:
        raise ValueError(
            f"returns and gammas must be equal non-empty 1-d, got {r.shape}, {g.shape}"
        )
    order = np.lexsort((g, -r))  # by -return, then gamma
    return int(order[0])


def gamma_sweep(
    scenarios: Sequence[dict],
    env_kwargs: dict | None = None,
    *,
    grid=None,
    step_deg: float = 1.0,
    slots: int = 256,
) -> tuple[np.ndarray, list[list[dict]]]:
    """``(grid, records)``: ``records[j][k]`` is scenario k under FixedGamma(grid[j])."""
    g = gamma_grid(step_deg) if grid is None else np.asarray(grid, dtype=float)
    scenarios = list(scenarios)
    items = [dict(s, gamma=float(x)) for x in g for s in scenarios]
    recs = evaluate(GammaSweep(), items, env_kwargs, slots=slots)
    n = len(scenarios)
    return g, [recs[j * n : (j + 1) * n] for j in range(len(g))]


def oracle_records(grid, table: list[list[dict]]) -> list[dict]:
    """Per scenario the record of its best gamma (``gamma`` added), from a sweep's table."""
    out = []
    for k in range(len(table[0]) if table else 0):
        j = best_index([table[jj][k]["return"] for jj in range(len(grid))], grid)
        out.append(dict(table[j][k], gamma=float(grid[j])))
    return out


def evaluate_oracle(
    scenarios: Sequence[dict],
    env_kwargs: dict | None = None,
    *,
    step_deg: float = 1.0,
    slots: int = 256,
) -> list[dict]:
    """For each scenario the best FixedGamma on a ``step_deg`` grid (by episodic return),
    chosen knowing the scenario.  Records as :func:`~agents.evaluation.evaluate`, plus
    ``gamma`` (the chosen one, deg)."""
    grid, table = gamma_sweep(scenarios, env_kwargs, step_deg=step_deg, slots=slots)
    return oracle_records(grid, table)


def constant_choice(grid, table: list[list[dict]]) -> dict:
    """The best constant gamma of a sweep's table: ``{"gamma_deg", "mean_return",
    "success_rate", "episodes", "grid": [...], "returns": [mean per gamma]}``."""
    means = [summarize(recs)["return"] for recs in table]
    j = best_index(means, grid)
    s = summarize(table[j])
    return {
        "gamma_deg": float(grid[j]),
        "mean_return": s["return"],
        "success_rate": s["success_rate"],
        "episodes": s["episodes"],
        "tie_break": TIE_BREAK,
        "grid": [float(x) for x in grid],
        "returns": [float(m) for m in means],
    }


def best_constant(
    validation: Sequence[dict],
    env_kwargs: dict | None = None,
    *,
    step_deg: float = CONSTANT_STEP_DEG,
    slots: int = 256,
) -> dict:
    """The best constant gamma on the validation scenarios (see :func:`constant_choice`)."""
    grid, table = gamma_sweep(validation, env_kwargs, step_deg=step_deg, slots=slots)
    return constant_choice(grid, table)
