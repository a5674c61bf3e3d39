"""How much of the oracle's margin on ``strong-v0`` a two-gamma rule of the wind captures.

A diagnostic for the README's "where there is room" paragraph: a policy that knows the mean
wind (as the privileged observation does) and picks one of two gammas by two thresholds,
    gamma = early if wind_north > north_min and |wind_east| > east_min else late,
with the thresholds and gammas chosen on 1000 *training* scenarios (seeds 3e8 + k, drawn from
``agents.scenarios.STRONG_WIND``), then evaluated on the 1000 scenarios of ``strong-v0``
next to the best fixed gamma and the oracle.  Prints a table and writes JSON
(default ``results/wind_rule.json``).

    python scripts/wind_rule.py [--out results/wind_rule.json]
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from agents.evaluation import GammaSweep, evaluate, evaluate_oracle  # noqa: E402
from agents.scenarios import STRONG_WIND, load_scenarios  # noqa: E402

TRAIN_SEED0 = 300_000_000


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
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "wind_rule.json")
    args = ap.parse_args(argv)
    train = []
    for k in range(1000):
        s = STRONG_WIND.sample(np.random.default_rng(TRAIN_SEED0 + k))
        train.append({"seed": TRAIN_SEED0 + k, "wind": [float(v) for v in s["wind"]]})
    grid = list(
        itertools.product(
            (0.0, 2.0, 4.0, 6.0), (18.0, 19.0, 20.0, 21.0, 22.0), (15.0, 18.0, 20.0, 22.0), (105.0,)
        )
    )
    fitted = {rule: score(run_rule(train, rule)) for rule in grid}
    best = max(grid, key=lambda r: (fitted[r][1], fitted[r][0]))
    test = load_scenarios("strong-v0")
    rows = {
        "fixed:105": score(run_rule(test, (0.0, 1e9, 105.0, 105.0))),
        "rule": score(run_rule(test, best)),
        "oracle (1 deg)": score(evaluate_oracle(test, step_deg=1.0)),
    }
    out = {
        "rule": dict(zip(("north_min", "east_min", "early_deg", "late_deg"), best, strict=True)),
        "fit_on_training_scenarios": {"success": fitted[best][0], "return": fitted[best][1]},
        "strong_v0": {k: {"success": v[0], "return": v[1]} for k, v in rows.items()},
    }
    print(f"rule fitted on {len(train)} training scenarios: {out['rule']}")
    for k, (succ, ret) in rows.items():
        print(f"  strong-v0 {k:16s} success {succ:.3f}  mean return {ret:.3f}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {args.out}")
    return out


if __name__ == "__main__":
    main()
