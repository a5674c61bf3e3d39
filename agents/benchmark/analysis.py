"""Statistics of a benchmark run (:mod:`agents.stats`).

Per policy: the success rate with its Wilson interval; means of the metrics with percentile
bootstrap CIs over episodes; the IQM of the return; for policies with several training seeds,
rliable's stratified bootstrap (runs resampled within each scenario) of the IQM / mean return
and of the success rate.  Against the reference (the best constant gamma chosen on the
validation set, ``best-constant``): the per-scenario return difference with its paired
bootstrap interval (:func:`agents.stats.paired_difference_interval`), the same for success
(the paired difference of the success rates: the scenarios both complete or both fail drop
out, so it is far tighter than two Wilson intervals side by side), the probability of
improvement, and the verdict (``wins`` only where the return's paired interval lies above 0).
"""

from __future__ import annotations

import numpy as np

from agents import stats
from agents.benchmark.specs import PolicySpec
from agents.evaluation import summarize
from agents.policies.search.oracle import best_index

METRICS = ("return", "completion_time", "lock_impulse", "transmission_impulse", "peak_roll_deg")


def episode_values(records, metric: str) -> np.ndarray:
    """Per-episode values of a metric, as :func:`agents.evaluation.summarize` averages them
    (completion time and lock impulse over successful episodes only)."""
    if metric == "success":
        return np.array([float(r["success"]) for r in records])
    if metric == "completion_time":
        return np.array([r["completion_time"] for r in records if r["success"]], dtype=float)
    if metric == "lock_impulse":
        return np.array(
            [(abs(r["I_B"]) + abs(r["I_C"])) / 2 for r in records if r["success"]], dtype=float
        )
    return np.array([r[metric] for r in records], dtype=float)


def _trim_mean(x, axis=-1):
    from scipy.stats import trim_mean

    return trim_mean(x, 0.25, axis=axis)


def best_listed_fixed(policies: list[PolicySpec], summaries: dict) -> str | None:
    """The best of the listed ``fixed:`` rows (the one tie-break rule)."""
    fixed = [p for p in policies if p.kind == "fixed"]
    if not fixed:
        return None
    j = best_index([summaries[p.label]["return"] for p in fixed], [p.gamma for p in fixed])
    return fixed[j].label


def returns_matrix(runs) -> np.ndarray:
    return np.array([[r["return"] for r in run] for run in runs], dtype=float)


def success_matrix(runs) -> np.ndarray:
    return np.array([[float(r["success"]) for r in run] for run in runs])


def paired_against(runs, reference_runs, boot: dict, backend: str) -> dict:
    """Return and success differences (policy minus reference) per scenario with their paired
    CIs, and P(improvement) of the return.  The verdict is the return's."""
    x, y = returns_matrix(runs), returns_matrix(reference_runs)
    diff, ci = stats.paired_difference_interval(x, y, **boot)
    sdiff, sci = stats.paired_difference_interval(
        success_matrix(runs), success_matrix(reference_runs), **boot
    )
    poi, poi_ci = stats.probability_of_improvement_interval(x, y, backend=backend, **boot)
    return {
        "return_difference": {"value": diff, "ci": list(ci)},
        "success_difference": {"value": sdiff, "ci": list(sci), "verdict": stats.verdict(sci)},
        "probability_of_improvement": {"value": poi, "ci": list(poi_ci)},
        "verdict": stats.verdict(ci),
    }


def analyze(
    policies: list[PolicySpec],
    episodes: dict,
    *,
    backend: str,
    reference: str | None = None,
    confidence: float = 0.95,
    reps: int = 2000,
    seed: int = 0,
) -> list[dict]:
    """Per-policy summaries with intervals; paired statistics against ``reference``."""
    boot = {"confidence": confidence, "reps": reps, "seed": seed}
    out = []
    for p in policies:
        runs = episodes[p.label]
        pooled = [r for run in runs for r in run]
        s = summarize(pooled)
        entry = p.describe()
        entry["episodes"] = s["episodes"]
        entry["successes"] = s["successes"]
        entry["success_rate"] = {
            "value": s["success_rate"],
            "ci": list(stats.wilson_interval(s["successes"], s["episodes"], confidence)),
            "interval": "wilson",
        }
        metrics = {}
        for m in METRICS:
            v = episode_values(pooled, m)
            metrics[m] = {
                "mean": s[m],
                "ci": list(stats.bootstrap_ci(v, np.mean, **boot)),
                "n": int(v.size),
            }
        r = episode_values(pooled, "return")
        metrics["return_iqm"] = {
            "value": stats.iqm(r),
            "ci": list(stats.bootstrap_ci(r, _trim_mean, **boot)),
            "n": int(r.size),
        }
        entry["metrics"] = metrics
        failures: dict = {}
        for rec in pooled:
            if rec["failure"] is not None:
                failures[rec["failure"]] = failures.get(rec["failure"], 0) + 1
        entry["failures"] = dict(sorted(failures.items()))
        if p.kind == "oracle":
            entry["oracle_gamma_mean"] = float(np.mean([rec["gamma"] for rec in pooled]))
        if p.runs:  # training seeds (learned and release-option policies)
            scores = returns_matrix(runs)
            success = success_matrix(runs)
            entry["per_run"] = [summarize(run) for run in runs]
            seeds = {"runs": len(runs), "tasks": scores.shape[1], "backend": backend}
            for name, mat, agg in (
                ("return_iqm", scores, "iqm"),
                ("return_mean", scores, "mean"),
                ("success_mean", success, "mean"),
            ):
                value, ci = stats.stratified_interval(mat, agg, backend=backend, **boot)
                seeds[name] = {"value": value, "ci": list(ci)}
            entry["over_seeds"] = seeds
        if reference is not None and p.label != reference:
            paired = paired_against(runs, episodes[reference], boot, backend)
            entry["paired"] = {"over": reference, **paired}
        out.append(entry)
    return out
