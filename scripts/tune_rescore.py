"""Re-score a tune.py study's completed trials on validation scenarios it did not select on.

    python scripts/tune_rescore.py [--out runs/tune_ppo] [--episodes 1000]

A trial's value (and its ``best/`` model) is the best of its validations on the first
``--val-episodes`` validation scenarios, and the study's best is the best of its trials on the
same scenarios: both maxima are biased upwards.  This evaluates each completed trial's
``best/`` model on the next ``--episodes`` validation scenarios (disjoint from those, never the
held-out set) and prints its mean return, its paired difference against the best constant
gamma (chosen on the selection scenarios, as train.py does) and against the defaults' trial,
with paired bootstrap 95 % intervals.  Bad arguments are one line on stderr (exit status 2);
``--help`` writes nothing.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from agents.policies.learned import canonical_algo
from deploy_env import checks
from deploy_env.cli import Parser, fail, interrupted, sigterm_as_interrupt

PROG = "scripts/tune_rescore.py"


def main(argv=None) -> None:
    with sigterm_as_interrupt():
        try:
            _main(argv)
        except KeyboardInterrupt as e:
            raise SystemExit(interrupted(PROG, e, "nothing written")) from None


def read_study(out: Path) -> tuple[list, dict, int, str]:
    """The completed trials (rows of trials.csv), their run directories of tune.py's ``out``, the selection's validation
    episodes and the algorithm, every file checked (a ValueError naming the file and field)."""
    table = out / "trials.csv"
    if not table.is_file():
        raise ValueError(f"--out {out}: no trials.csv (not a tune.py study)")
    try:
        with open(table, newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        rows = [r for r in rows if r["state"] == "complete"]
        dirs = {r["trial"]: out / f"trial_{int(r['trial']):03d}" for r in rows}
        for r in rows:
            float(r["value"]), r["source"].strip()
    except (UnicodeDecodeError, csv.Error) as e:
        raise ValueError(f"{table}: not a tune.py trials.csv ({e})") from None
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(
            f"{table}: not a tune.py trials.csv (a column of 'state', "
            f"'trial' (an integer), 'value' (a number), 'source' is missing or bad: {e})"
        ) from None
    if not rows:
        raise ValueError(f"--out {out}: no completed trial in trials.csv")
    for d in dirs.values():
        if not (d / "best" / "model.zip").is_file() or not (d / "config.json").is_file():
            raise ValueError(f"--out {out}: {d} lacks best/model.zip or config.json")
    cfg = next(iter(dirs.values())) / "config.json"
    try:
        config = json.loads(cfg.read_text())
        n_sel = checks.integer(f"{cfg}: args.val_episodes", config["args"]["val_episodes"], 1)
        algo = canonical_algo(config["args"]["algo"])
    except (KeyError, TypeError) as e:
        raise ValueError(f"{cfg}: not a train.py config.json (no args.{e})") from None
    except ValueError as e:
        raise ValueError(f"{cfg}: {e}") from None
    return rows, dirs, n_sel, algo


def _main(argv=None) -> None:
    p = Parser(prog=PROG, description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, default=Path("runs") / "tune_ppo", help="tune.py's --out")
    p.add_argument("--episodes", type=int, default=1000, help="fresh validation scenarios")
    args = p.parse_args(argv)
    if not 1 <= args.episodes <= 100_000:
        raise fail(PROG, f"--episodes must be in [1, 100000], got {args.episodes}")
    table = args.out / "trials.csv"
    if not table.is_file():
        raise fail(PROG, f"--out {args.out}: no trials.csv (not a tune.py study)")
    try:
        rows, dirs, n_sel, algo = read_study(args.out)
    except ValueError as e:
        raise fail(PROG, str(e)) from None

    import numpy as np

    from agents import stats
    from agents.evaluation import evaluate
    from agents.policies.fixed_gamma import FixedGamma
    from agents.policies.learned import load_policy
    from agents.policies.search.oracle import best_constant
    from agents.training.run import VALIDATION_RANGE, validation_scenarios

    scenarios = validation_scenarios(n_sel + args.episodes)
    selection, fresh = scenarios[:n_sel], scenarios[n_sel:]
    g = best_constant(selection, {})["gamma_deg"]
    ref = np.array([r["return"] for r in evaluate(FixedGamma(g), fresh, {})])
    print(
        f"{VALIDATION_RANGE} scenarios {n_sel}..{n_sel + args.episodes - 1} (the trials selected "
        f"on 0..{n_sel - 1}); best constant {g:g} deg (chosen on 0..{n_sel - 1}): {ref.mean():.4f}"
    )
    returns = {}
    for r in rows:
        policy = load_policy(dirs[r["trial"]] / "best", algo, {})
        returns[r["trial"]] = np.array([e["return"] for e in evaluate(policy, fresh, {})])
    default = next((r["trial"] for r in rows if r["source"] == "defaults"), None)
    for r in rows:
        x = returns[r["trial"]]
        d, ci = stats.paired_difference_interval(x, ref)
        line = (
            f"trial {r['trial']:>3} ({r['source']}): study value {float(r['value']):.4f}, "
            f"fresh {x.mean():.4f}, vs best constant {d:+.4f} [{ci[0]:+.4f}, {ci[1]:+.4f}]"
        )
        if default is not None and r["trial"] != default:
            d, ci = stats.paired_difference_interval(x, returns[default])
            line += f", vs defaults {d:+.4f} [{ci[0]:+.4f}, {ci[1]:+.4f}]"
        print(line, flush=True)


if __name__ == "__main__":
    main()
