"""Paired comparison of two policies of one benchmark run (its ``--json``), not only against the
best constant:

    python -m agents.benchmark.compare results/bench.json "ppo:runs/a/ppo_seed*/best" \\
        "ppo:runs/b/ppo_seed*/best"

prints the per-scenario difference of the return and of the success (the first policy minus the
second) with the benchmark's paired bootstrap interval (the scenarios resampled, and the first
policy's training seeds; the second averaged over its seeds, as the benchmark's Δ columns treat
the constant) and the verdict.  Both policies ran on the same scenarios of the same run, so the
pairing is by scenario.  Bad arguments are one line on stderr (exit status 2).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from agents import stats
from agents.benchmark.analysis import returns_matrix, success_matrix
from agents.benchmark.results_file import read_results
from agents.cliutil import add_bootstrap_arguments
from deploy_env.cli import Parser, run

PROG = "python -m agents.benchmark.compare"


def paired_comparison(episodes: dict, first: str, second: str, **boot) -> dict:
    """``{"return": (point, (lo, hi), verdict), "success": ...}`` of ``first`` minus
    ``second`` from a benchmark JSON's ``episodes`` (label -> runs -> records)."""
    for label in (first, second):
        if label not in episodes:
            raise ValueError(f"no policy {label!r} in the run; it has {sorted(episodes)}")
    out = {}
    for name, matrix in (("return", returns_matrix), ("success", success_matrix)):
        x, y = matrix(episodes[first]), matrix(episodes[second])
        if x.shape[1] != y.shape[1]:
            raise ValueError(f"{first!r} and {second!r} ran on different numbers of scenarios")
        point, ci = stats.paired_difference_interval(x, y, **boot)
        out[name] = (point, ci, stats.verdict(ci))
    return out


def main(argv=None) -> dict:
    p = Parser(prog=PROG, description=__doc__.split("\n")[0])
    p.add_argument("json", type=Path, help="a benchmark run's --json")
    p.add_argument("first", help="policy label (as in the table), minus")
    p.add_argument("second", help="policy label")
    add_bootstrap_arguments(p)
    args = p.parse_args(argv)
    try:
        episodes = read_results(args.json, ("episodes",))["episodes"]
    except ValueError as e:
        p.error(str(e))
    try:
        out = paired_comparison(
            episodes, args.first, args.second, reps=args.bootstrap_reps, seed=args.bootstrap_seed
        )
    except ValueError as e:
        p.error(str(e))
    runs = (len(episodes[args.first]), len(episodes[args.second]))
    scenarios = int(np.asarray(returns_matrix(episodes[args.first])).shape[1])
    print(
        f"{args.first} ({runs[0]} runs) minus {args.second} ({runs[1]} runs), {scenarios} scenarios:"
    )
    for name, (point, (lo, hi), verdict) in out.items():
        print(f"  {name:7s} {point:+.4f} [{lo:+.4f}, {hi:+.4f}]  {verdict}")
    return out


if __name__ == "__main__":
    raise SystemExit(run(main, prog=PROG))
