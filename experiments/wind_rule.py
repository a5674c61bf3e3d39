"""How much of the oracle's margin on ``strong-v2`` a two-gamma rule of the wind captures.

A diagnostic for the README's "where there is room" paragraph: a policy that knows the mean
wind (as the privileged observation does) and picks one of two gammas by two thresholds,
    gamma = early if wind_north > north_min and |wind_east| > east_min else late,
with the thresholds and gammas chosen on 1000 *training* scenarios (seeds 3e8 + k, in the
``training`` range, drawn from ``agents.scenarios.STRONG_WIND``), then evaluated on the test set
``strong-v2`` next to the best constant gamma (chosen on ``validation-strong-v2``, the 1-deg
grid) and the oracle.  Prints a table and writes JSON (default ``results/wind_rule.json``).

    python -m experiments.wind_rule [--out results/wind_rule.json] [--episodes N]

Bad arguments are one line on stderr (exit status 2); ``--help`` writes nothing.
"""

from __future__ import annotations

import itertools
import json

import numpy as np

from agents.evaluation import evaluate
from agents.policies.fixed_gamma import GammaSweep
from agents.policies.search.oracle import best_constant, evaluate_oracle
from agents.scenarios import STRONG_WIND, load_scenarios
from agents.scenarios.seeds import check_training_seed, pool_base
from deploy_env.cli import Parser, fail, interrupted, sigterm_as_interrupt
from deploy_env.files import OutputPathError, atomic_write, check_output_path

PROG = "experiments/wind_rule.py"
TRAIN_SEED0 = pool_base("wind-rule")  # 3e8: the training pool of its fitting set


def rule_gamma(wind, north_min, east_min, early, late) -> float:
    return early if (wind[0] > north_min and abs(wind[1]) > east_min) else late


def run_rule(scenarios, rule) -> list[dict]:
    items = [dict(s, gamma=rule_gamma(s["wind"], *rule)) for s in scenarios]
    return evaluate(GammaSweep(), items, slots=256)


def score(records) -> tuple[float, float]:
    return (
        float(np.mean([r["success"] for r in records])),
        float(np.mean([r["return"] for r in records])),
    )


def main(argv=None) -> dict:
    ap = Parser(prog=PROG, description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="results/wind_rule.json")
    ap.add_argument("--episodes", type=int, default=1000, help="scenarios of each set (1000)")
    args = ap.parse_args(argv)
    if not 1 <= args.episodes <= 1000:
        raise fail(PROG, f"--episodes must be in [1, 1000], got {args.episodes}")
    try:
        check_output_path(args.out, "--out")
    except OutputPathError as e:
        raise fail(PROG, str(e)) from None
    with sigterm_as_interrupt():
        try:
            return _run(args)
        except KeyboardInterrupt as e:
            raise SystemExit(interrupted(PROG, e)) from None


def _run(args) -> dict:
    n = args.episodes
    train = []
    for k in range(n):
        seed = check_training_seed(TRAIN_SEED0 + k)
        s = STRONG_WIND.sample(np.random.default_rng(seed))
        train.append({"seed": seed, "wind": [float(v) for v in s["wind"]]})
    grid = list(
        itertools.product(
            (0.0, 2.0, 4.0, 6.0), (18.0, 19.0, 20.0, 21.0, 22.0), (15.0, 18.0, 20.0, 22.0), (105.0,)
        )
    )
    fitted = {rule: score(run_rule(train, rule)) for rule in grid}
    best = max(grid, key=lambda r: (fitted[r][1], fitted[r][0]))
    constant = best_constant(load_scenarios("validation-strong-v2")[:n])
    g = constant["gamma_deg"]
    test = load_scenarios("strong-v2")[:n]
    rows = {
        f"best constant {g:g}": score(run_rule(test, (0.0, 1e9, g, g))),
        "rule": score(run_rule(test, best)),
        "oracle (1 deg)": score(evaluate_oracle(test, step_deg=1.0)),
    }
    out = {
        "rule": dict(zip(("north_min", "east_min", "early_deg", "late_deg"), best, strict=True)),
        "fit_on_training_scenarios": {"success": fitted[best][0], "return": fitted[best][1]},
        "best_constant": {k: v for k, v in constant.items() if k not in ("grid", "returns")},
        "strong_v1": {k: {"success": v[0], "return": v[1]} for k, v in rows.items()},
    }
    print(f"rule fitted on {len(train)} training scenarios: {out['rule']}")
    for k, (succ, ret) in rows.items():
        print(f"  strong-v2 {k:20s} success {succ:.3f}  mean return {ret:.3f}")
    atomic_write(args.out, json.dumps(out, indent=2) + "\n", "--out")
    print(f"wrote {args.out}")
    return out


if __name__ == "__main__":
    main()
