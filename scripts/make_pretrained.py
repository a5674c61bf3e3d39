"""Copy the headline policies into the package (``agents/pretrained/``) and write their cards.

    python scripts/make_pretrained.py [--sweep runs/sweep] [--distill runs/distill]
        [--variants random note strong gusty] [--replace]

Each shipped policy: the best checkpoint of a train.py run of the sweep (or a distilled
student), its run's ``config.json``, and ``card.json`` (:mod:`agents.pretrained`), whose
``test`` entry is the policy's result on the first 100 scenarios of its variant's test set,
measured here; ``tests/test_pretrained.py`` replays it.  A name that is already shipped is
refused unless ``--replace`` is given (its old files are then removed first).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from agents import pretrained
from agents.evaluation import evaluate, summarize
from agents.policies.learned import load_policy
from agents.scenarios.files import load_scenarios
from agents.scenarios.sets import FAMILIES, family_set_name
from deploy_env.cli import Parser

ROOT = Path(__file__).resolve().parents[1]

TEST_EPISODES = 100


VARIANTS = ("random", "note", "strong", "gusty")


def names_of(variant: str) -> tuple[str, str]:
    """(PPO prefix, student name) of a variant's shipped policies."""
    suffix = "" if variant == "random" else f"-{variant}"
    return f"ppo{suffix}", f"student{suffix}/seed0"


def shipped(sweep: Path, distill: Path, variants=("random", "note")) -> list:
    """(name, variant, model directory, run directory) of every policy to ship: the ten PPO
    seeds' best checkpoints of the default task, seed 0's of each other variant, and each
    variant's student."""
    items = []
    for v in variants:
        ppo, student = names_of(v)
        for k in range(10 if v == "random" else 1):
            d = sweep / f"{v}/ppo/seed{k}"
            items.append((f"{ppo}/seed{k}", v, d / "best", d))
        d = distill / v / "seed0"
        items.append((student, v, d, d))
    return items


def card(name: str, variant: str, model_dir: Path, run_dir: Path) -> dict:
    cfg = json.loads((run_dir / "config.json").read_text())
    env_kwargs = dict(FAMILIES[variant].env_kwargs)
    test_set = family_set_name(variant)
    scenarios = load_scenarios(test_set)[:TEST_EPISODES]
    policy = load_policy(model_dir)
    s = summarize(evaluate(policy, scenarios, env_kwargs or None))
    versions = cfg.get("versions", {})
    entry = {
        "name": name,
        "env_id": FAMILIES[variant].spec.id,
        "variant": variant,
        "algo": cfg.get("args", {}).get("algo", "ppo"),
        "code_version": {
            "deploy_env": versions.get("deploy_env"),
            "revision": (versions.get("git") or {}).get("commit"),
            "torch": versions.get("torch"),
        },
        "test": {
            "scenario_set": test_set,
            "episodes": s["episodes"],
            "successes": s["successes"],
            "mean_return": s["return"],
        },
    }
    if "distillation" in cfg:
        rec = cfg["distillation"]
        entry["source"] = "distilled"
        entry["command"] = (
            f"python -m agents.training.distill student --variant {variant} --teachers "
            f'"runs/sweep/{variant}/ppo/seed*/best" --cache runs/distill/cache_{variant} --init '
            f"runs/sweep/{variant}/ppo/seed0/best --out runs/distill/{variant}/seed0"
        )
        entry["validation"] = {"pool_success_of_the_teachers": rec.get("union_success")}
    else:
        res = json.loads((run_dir / "results.json").read_text())
        best = next(e for e in res["validation_history"] if e["step"] == res["best_step"])
        entry["source"] = "best"
        entry["command"] = f"python train.py --variant {variant} --seed {cfg['args']['seed']}"
        entry["validation"] = {
            "episodes": cfg["args"]["val_episodes"],
            "step": res["best_step"],
            "mean_return": res["best_val_return"],
            "success_rate": best["success_rate"],
        }
    return entry


def main(argv=None) -> int:
    ap = Parser(prog="python scripts/make_pretrained.py", description=__doc__)
    ap.add_argument("--sweep", type=Path, default=Path("runs/sweep"))
    ap.add_argument("--distill", type=Path, default=Path("runs/distill"))
    ap.add_argument(
        "--variants",
        nargs="+",
        choices=VARIANTS,
        default=["random", "note"],
        help="the variants whose policies to ship (default: random note)",
    )
    ap.add_argument("--replace", action="store_true", help="replace shipped policies")
    args = ap.parse_args(argv)
    items = shipped(args.sweep, args.distill, args.variants)
    for name, _, model_dir, run_dir in items:  # every input checked before anything is written
        for f in (model_dir / "model.zip", run_dir / "config.json"):
            if not f.is_file():
                raise SystemExit(f"make_pretrained: {f} not found (for {name})")
        if (pretrained.ROOT / name).exists() and not args.replace:
            raise SystemExit(f"make_pretrained: {name} is shipped already; give --replace")
    for name, variant, model_dir, run_dir in items:
        c = card(name, variant, model_dir, run_dir)
        dest = pretrained.ROOT / name
        if dest.exists():
            shutil.rmtree(dest)
        dest.mkdir(parents=True)
        for f in ("model.zip", "vecnormalize.pkl"):
            if (model_dir / f).is_file():
                shutil.copyfile(model_dir / f, dest / f)
        shutil.copyfile(run_dir / "config.json", dest / "config.json")
        (dest / pretrained.CARD).write_text(json.dumps(c, indent=1) + "\n")
        t = c["test"]
        print(
            f"{name}: {t['successes']}/{t['episodes']} on {t['scenario_set']}, return {t['mean_return']:.3f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
