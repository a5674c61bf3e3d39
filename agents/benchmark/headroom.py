"""How much room each task variant leaves a policy: the headroom tables.

    python -m agents.benchmark.headroom [--variants random,strong,gusty] [--episodes 300]
        [--validation-episodes 300] [--plan-episodes 100] [--plan-every 4]
        [--plan-oracle-failures] [--plan-bases ppo:RUN_DIR ...]
        [--policies release:FILE,... ppo:RUN_DIR ...]
        [--json results/headroom.json]
        [--markdown results/headroom.md]

For each variant (its scenario family: ``random`` = ``WingDeploy-v2``, ``strong`` =
``WingDeployStrong-v2``, ``gusty`` = ``WingDeployGusty-v2``, ``note`` = ``WingDeployNote-v2``,
run on that variant's aircraft), on the first ``--episodes`` scenarios of its test set:

* **best constant**: the best of the 1-deg grid over [0, 120] deg chosen on the first
  ``--validation-episodes`` scenarios of its validation set (the honest baseline);
* **open-loop oracle**: the best gamma of the same grid per scenario (knows the scenario);
* **clairvoyant planner** (:class:`~agents.policies.search.planner.ClairvoyantPlanner`), on
  the first ``--plan-episodes`` test scenarios, started from each scenario's oracle gamma,
  deciding every ``--plan-every`` control steps: engage / release sequences, re-engagement
  included (it knows the whole wind); with ``--plan-bases`` the learned models given there
  (memoryless, every training seed) are further base continuations of its rollout, so that it
  is at least each of them; a lower bound on the ceiling of any policy;
* with ``--plan-oracle-failures``, the planner on every test scenario the oracle fails: how
  many a closed loop saves that no gamma saves (a lower bound on the ceiling's success rate);
* the policies of ``--policies`` (benchmark tokens, :mod:`agents.benchmark.specs`), each
  training seed run on the test scenarios.

Every row: success rate [Wilson 95 %], mean return, and the paired per-scenario return
difference against the best constant [paired bootstrap 95 %] with the verdict; the planner's
rows are on its subset, next to the constant and the oracle on the same subset.  Bad arguments
are one line on stderr (exit status 2), the outputs checked before any work (not an input, not
a link, ``--json`` and ``--markdown`` not one file); ``--help`` writes nothing; SIGINT / SIGTERM
write nothing (exit status 130 / 143).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from agents.benchmark.specs import BenchmarkError, input_paths, parse_policies, prepare_learned
from agents.evaluation import comparison_row, summarize
from agents.policies.search.oracle import constant_choice, gamma_sweep, oracle_records
from agents.policies.search.planner import ClairvoyantPlanner
from agents.scenarios import load_scenarios
from agents.scenarios.sets import FAMILIES, family_set_name
from deploy_env.cli import Parser, fail, interrupted, named_int_in, run, sigterm_as_interrupt
from deploy_env.files import OutputPathError, check_outputs
from deploy_env.outputs import StagedOutputs

PROG = "python -m agents.benchmark.headroom"


def variant_headroom(
    family: str,
    episodes: int,
    validation_episodes: int,
    plan_episodes: int,
    plan_every: int,
    policies: list,
    log=print,
    plan_failures: bool = False,
    plan_bases: tuple = (),
) -> dict:
    """The headroom of one variant (see the module docstring)."""
    test_name = family_set_name(family)
    val_name = family_set_name(family, True)
    test = load_scenarios(test_name)[:episodes]
    val = load_scenarios(val_name)[:validation_episodes]
    env_kwargs = FAMILIES[family].env_kwargs  # the variant's parameter changes (note's)
    t0 = time.perf_counter()
    grid, val_table = gamma_sweep(val, env_kwargs)
    choice = constant_choice(grid, val_table)
    _, table = gamma_sweep(test, env_kwargs)
    j = int(np.flatnonzero(grid == choice["gamma_deg"])[0])
    constant = table[j]
    oracle = oracle_records(grid, table)
    log(
        f"{test_name}: best constant {choice['gamma_deg']:g} deg, sweeps {time.perf_counter() - t0:.0f} s"
    )
    label = f"best constant ({choice['gamma_deg']:g} deg, on {val_name})"
    rows = [
        comparison_row(label, constant, None),
        comparison_row("open-loop oracle (1 deg)", oracle, constant),
    ]
    for spec in policies:
        kw = {**spec.env_kwargs, **env_kwargs}
        recs = [spec.impl.run(w, test, kw, 64) for w in spec.worker_specs()]
        for k, r in enumerate(recs):
            rows.append(
                comparison_row(
                    f"{spec.label} seed {k}" if len(recs) > 1 else spec.label, r, constant
                )
            )
        log(f"{test_name}: {spec.label} done")
    plan_rows = []
    planner = ClairvoyantPlanner(env_kwargs, every=plan_every, base_policies=plan_bases)
    if plan_episodes > 0:
        m = min(plan_episodes, len(test))
        t1 = time.perf_counter()
        plans = [
            planner.plan(s, extra_gammas=[o["gamma"]])
            for s, o in zip(test[:m], oracle[:m], strict=True)
        ]
        log(f"{test_name}: planner on {m} scenarios, {time.perf_counter() - t1:.0f} s")
        c_m, o_m = constant[:m], oracle[:m]
        plan_rows = [
            comparison_row(f"best constant (first {m})", c_m, None),
            comparison_row(f"open-loop oracle (first {m})", o_m, c_m),
            comparison_row(
                f"clairvoyant planner (first {m}, every {plan_every} steps)", plans, c_m
            ),
        ]
        gain = np.array([p["return"] - o["return"] for p, o in zip(plans, o_m, strict=True)])
        plan_rows[-1] |= {
            "beyond_oracle": int(np.sum(gain > 1e-9)),
            "reengaged": int(sum(p["reengaged"] for p in plans)),
            "saved_beyond_oracle": int(
                sum(p["success"] and not o["success"] for p, o in zip(plans, o_m, strict=True))
            ),
        }
    failures = None
    if plan_failures:  # the ceiling's success: can a closed loop save what no gamma saves?
        lost = [k for k, o in enumerate(oracle) if not o["success"]]
        saved = [
            k for k in lost if planner.plan(test[k], extra_gammas=[oracle[k]["gamma"]])["success"]
        ]
        n_ok = sum(bool(o["success"]) for o in oracle)
        failures = {
            "oracle_failures": len(lost),
            "planner_saved": len(saved),
            "saved_scenarios": saved,
            "plan_bases": len(plan_bases),
            "ceiling_success_rate": (n_ok + len(saved)) / len(test),
        }
        log(f"{test_name}: planner saves {len(saved)} of the oracle's {len(lost)} failures")
    return {
        "variant": FAMILIES[family].spec.id,
        "winds": FAMILIES[family].text,
        "env_kwargs": env_kwargs,
        "test_set": test_name,
        "validation_set": val_name,
        "best_constant_deg": choice["gamma_deg"],
        "oracle_margin_pct": 100.0
        * (summarize(oracle)["return"] - summarize(constant)["return"])
        / abs(summarize(constant)["return"]),
        "rows": rows,
        "planner_rows": plan_rows,
        "planner_on_oracle_failures": failures,
    }


def load_plan_bases(tokens) -> tuple:
    """The planner's learned base policies: every training seed of each ``ALGO:RUN_DIR``
    token (memoryless models only; the planner refuses recurrent ones)."""
    from agents.policies.learned import load_policy

    bases = []
    for spec in parse_policies(tokens) if tokens else []:
        if spec.kind != "learned":
            raise BenchmarkError(
                f"--plan-bases: {spec.label!r} is not a learned model (ALGO:RUN_DIR)"
            )
        bases += [load_policy(r, spec.params["algo"], {}) for r in spec.runs]
    return tuple(bases)


def _fmt_row(r: dict) -> str:
    lo, hi = r["success_ci"]
    delta = "-"
    if "delta_return" in r:
        dlo, dhi = r["delta_ci"]
        delta = f"{r['delta_return']:+.4f} [{dlo:+.4f}, {dhi:+.4f}] {r['verdict']}"
    return (
        f"| {r['policy']} | {r['episodes']} | {r['success_rate']:.3f} [{lo:.3f}, {hi:.3f}] | "
        f"{r['mean_return']:.4f} | {delta} |"
    )


def markdown(results: list[dict], command: str) -> str:
    lines = [f"Headroom tables (`{command}`).", ""]
    for v in results:
        lines += [
            f"**`{v['variant']}`** ({v['winds']}); test set `{v['test_set']}`, best constant "
            f"chosen on `{v['validation_set']}`; the oracle's margin over the best constant: "
            f"{v['oracle_margin_pct']:.2f} % of its return.",
            "",
            "| policy | episodes | success [95 % CI] | return | Δ return vs best constant [95 % CI] |",
            "|---|---|---|---|---|",
        ]
        lines += [_fmt_row(r) for r in v["rows"] + v["planner_rows"]]
        if v["planner_rows"]:
            p = v["planner_rows"][-1]
            lines += [
                "",
                f"The planner beats the oracle on {p['beyond_oracle']} of {p['episodes']} "
                f"scenarios, re-engages in {p['reengaged']}, and completes "
                f"{p['saved_beyond_oracle']} that the oracle does not.",
            ]
        f = v.get("planner_on_oracle_failures")
        if f:
            lines += [
                "",
                f"On the oracle's {f['oracle_failures']} failures the planner"
                + (
                    f" (with {f['plan_bases']} learned base policies)"
                    if f.get("plan_bases")
                    else ""
                )
                + f" saves {f['planner_saved']}: the closed-loop ceiling of the success rate is "
                f"at least {f['ceiling_success_rate']:.3f}.",
            ]
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = Parser(
        prog=PROG,
        description="Headroom of each task variant: best constant gamma, "
        "open-loop oracle, clairvoyant planner and learned policies.",
    )
    ap.add_argument(
        "--variants",
        default="random,strong,gusty",
        help=f"comma-separated, each once, of {', '.join(FAMILIES)} (random,strong,gusty)",
    )
    ap.add_argument(
        "--episodes", type=named_int_in("--episodes", 1, 1000), default=300, help="(300)"
    )
    ap.add_argument(
        "--validation-episodes",
        type=named_int_in("--validation-episodes", 1, 1000),
        default=300,
        help="(300)",
    )
    ap.add_argument(
        "--plan-episodes", type=named_int_in("--plan-episodes", 0, 1000), default=100, help="(100)"
    )
    ap.add_argument(
        "--plan-every", type=named_int_in("--plan-every", 1, 1000), default=4, help="(4)"
    )
    ap.add_argument(
        "--plan-oracle-failures",
        action="store_true",
        help="also run the planner on every test scenario the oracle fails (the ceiling's success)",
    )
    ap.add_argument(
        "--plan-bases",
        nargs="*",
        default=[],
        help="learned models (ALGO:RUN_DIR, globs) as further base policies of the planner",
    )
    ap.add_argument("--policies", nargs="*", default=[])
    ap.add_argument("--json", default=None)
    ap.add_argument("--markdown", default=None)
    args = ap.parse_args(argv)
    try:
        families = [f.strip() for f in args.variants.split(",") if f.strip()]
        for f in families:
            if f not in FAMILIES:
                raise ValueError(f"--variants: unknown variant {f!r}; known {list(FAMILIES)}")
        if not families:
            raise ValueError(f"--variants: give at least one of {', '.join(FAMILIES)}")
        twice = sorted({f for f in families if families.count(f) > 1})
        if twice:
            raise ValueError(f"--variants: {', '.join(twice)} listed twice; give each once")
        policies = parse_policies(args.policies) if args.policies else []
        bases = parse_policies(args.plan_bases) if args.plan_bases else []
        check_outputs(
            [("--json", args.json), ("--markdown", args.markdown)],
            input_paths(policies + bases),
        )
        policies = prepare_learned(policies, {}) if policies else []
        plan_bases = load_plan_bases(args.plan_bases)
    except (ValueError, BenchmarkError, OutputPathError, FileNotFoundError) as e:
        raise fail(PROG, str(e)) from None
    command = "python -m agents.benchmark.headroom " + " ".join(
        sys.argv[1:] if argv is None else argv
    )
    out = StagedOutputs()
    try:
        with sigterm_as_interrupt():
            results = [
                variant_headroom(
                    f,
                    args.episodes,
                    args.validation_episodes,
                    args.plan_episodes,
                    args.plan_every,
                    policies,
                    log=lambda m: print(m, file=sys.stderr, flush=True),
                    plan_failures=args.plan_oracle_failures,
                    plan_bases=plan_bases,
                )
                for f in families
            ]
            text = markdown(results, command.strip())
            with out:  # both outputs or neither (deploy_env.outputs)
                if args.json:
                    doc = json.dumps({"command": command, "variants": results}, indent=1)
                    out.write(args.json, doc, "--json")
                if args.markdown:
                    out.write(args.markdown, text, "--markdown")
                print(text, flush=True)
    except KeyboardInterrupt as e:
        return interrupted(
            PROG, e, "after every output was written" if out.committed else "nothing written"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(run(main, prog=PROG))
