"""How many scenarios some run completes, over one or more benchmark runs (their ``--json``) on
the same scenario set: a lower bound on the ceiling of the success rate (a scenario that any
policy completes can be completed), beside the clairvoyant planner's bound.

    python -m agents.benchmark.union results/bench_a.json results/bench_b.json

prints the count, the scenarios that no run completes (index, seed, wind, failures by kind) and
each policy's own union.  The runs must share the scenario set (its sha256).  Bad arguments are
one line on stderr (exit status 2).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from agents.benchmark.analysis import success_matrix
from agents.benchmark.results_file import read_results
from deploy_env.cli import Parser, run

PROG = "python -m agents.benchmark.union"


def completed_by_any(results: list[dict]) -> dict:
    """``{"completed": n, "scenarios": N, "never": [...], "per_policy": {label: n}}`` over the
    benchmark results (each a ``--json``'s ``results``); a label met in several files is
    counted once (the first)."""
    sha = {r["scenario_set"]["sha256"] for r in results}
    if len(sha) != 1:
        raise ValueError(f"the runs are on different scenario sets (sha256 {sorted(sha)})")
    episodes: dict = {}
    for r in results:
        for label, runs in r["episodes"].items():
            episodes.setdefault(label, runs)
    per = {label: success_matrix(runs).max(axis=0) for label, runs in episodes.items()}
    done = np.max(np.array(list(per.values())), axis=0)
    scenarios = results[0]["scenarios"]
    never = []
    for i in np.flatnonzero(done == 0):
        kinds = Counter(run[i]["failure"] for runs in episodes.values() for run in runs)
        never.append({"index": int(i), **scenarios[i], "failures": dict(sorted(kinds.items()))})
    return {
        "completed": int(done.sum()),
        "scenarios": int(done.size),
        "never": never,
        "per_policy": {label: int(v.sum()) for label, v in per.items()},
    }


def main(argv=None) -> dict:
    p = Parser(prog=PROG, description=__doc__.split("\n")[0])
    p.add_argument("json", type=Path, nargs="+", help="benchmark runs' --json")
    args = p.parse_args(argv)
    try:
        results = [
            read_results(path, ("scenario_set", "scenarios", "episodes")) for path in args.json
        ]
    except ValueError as e:
        p.error(str(e))
    try:
        out = completed_by_any(results)
    except (ValueError, KeyError) as e:
        p.error(str(e))
    print(f"completed by some run: {out['completed']} of {out['scenarios']}")
    for label, n in out["per_policy"].items():
        print(f"  {label}: {n}")
    print(f"completed by none: {len(out['never'])}")
    for s in out["never"]:
        wind = ", ".join(f"{w:+.2f}" for w in s["wind"])
        print(f"  #{s['index']} seed {s['seed']} wind ({wind}) m/s: {s['failures']}")
    return out


if __name__ == "__main__":
    raise SystemExit(run(main, prog=PROG))
