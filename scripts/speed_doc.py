"""Write ``docs/speed.md`` from the benchmark results under ``results/speed/``.

Every figure of the page comes from one of these files, written by the command named beside
it; ``tests/test_docs_speed.py`` checks that the page is the one this script generates from
them.

    python scripts/speed_doc.py [--check]
"""

from __future__ import annotations

import json
from pathlib import Path

from deploy_env import cli
from deploy_env.files import atomic_write

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results" / "speed"
PAGE = ROOT / "docs" / "speed.md"

ENV_CASES = (
    ("single_raw_random", "single env, random actions"),
    ("single_raw_engaged", "single env, always engaged"),
    ("cartpole_raw_random", "CartPole-v1 (yardstick), random actions"),
    ("vector_16_serial", "vector env N = 16, serial kernel"),
    ("vector_256_serial", "vector env N = 256, serial kernel"),
    ("vector_256_parallel", "vector env N = 256, `parallel=True`"),
    ("vector_1024_serial", "vector env N = 1024, serial kernel"),
    ("vector_1024_parallel", "vector env N = 1024, `parallel=True`"),
)


REFS = {  # the versions compared with, as the tables name them
    "b0f80f7": "before the full model",
    "bb31196": "the full model before the speed work",
    "459c813": "the event location before the slopes",
    "235d531": "the step kernel before the reference-counting cut",
    "c153936": "the stop release before the held-partner rule",
    "2cbc2c3": "the clutch's slip rule before it was written once",
    "a19ae6b": "the step kernel before its small functions were inlined",
    "51ec8ff": "the code before the info row, the kernel's buffers and the compiled record loop",
    "c375fc5": "the resets before their launch was kept",
    "cf51d2c": "the wake's edges before they stopped at the floor",
    "bd39b09": "the resets before their seeds were hashed compiled",
    "e1bff52": "the step before its work arrays moved onto the stack",
    "47fc5bb": "the vector env before its infos were batched",
}
TARGETS_AGAINST = (
    "b0f80f7"  # the speed targets are stated against the version before the full model
)


def _load(name: str) -> dict | None:
    path = RESULTS / name
    return json.loads(path.read_text()) if path.is_file() else None


def _load_text(doc: dict) -> str:
    """The one-minute load averages at a run's start and end (the bench scripts' own keys, or
    ``bench_physics.py``'s in its ``meta``)."""
    meta = doc.get("meta", {})
    a = doc.get("loadavg_start", meta.get("load_average_start"))
    b = doc.get("loadavg_end", meta.get("load_average_end"))
    return f"load average {a[0]:.2f} at the start, {b[0]:.2f} at the end" if a and b else ""


def env_section(ref: str) -> list[str]:
    doc = _load(f"bench_env_vs_{ref}.json")
    if doc is None:
        return []
    now, old = doc["median_steps_per_s"]["now"], doc["median_steps_per_s"]["ref"]
    ids = doc["env_ids"]
    name = REFS[ref]
    lines = [
        f"### Environment throughput against {name}",
        "",
        f"`python scripts/bench_env.py --against {ref} --rounds {doc['rounds']} --seconds "
        f"{doc['seconds_per_case']:g} --sizes 16 --out results/speed/bench_env_vs_{ref}.json`: "
        f"{doc['rounds']} alternating rounds, one process per checkout and round, medians "
        f"(env-steps per wall-clock second, resets included; {_load_text(doc)}; this checkout "
        f"`{ids['now']}`, {name} `{ids['ref']}`).",
        "",
        f"| case | this version | {name} | ratio |",
        "|---|---:|---:|---:|",
    ]
    for key, label in ENV_CASES:
        if key in now and key in old:
            lines.append(
                f"| {label} | {now[key]:,.0f} | {old[key]:,.0f} | {now[key] / old[key]:.2f} |"
            )
    c = doc["single_over_cartpole"]
    lines += [
        "",
        f"Single env over CartPole-v1: {c['now']:.3f} (this version), {c['ref']:.3f} ({ref}). "
        "The host's noise: CartPole-v1, the same code in both, ran "
        + " and ".join(
            f"{_round_range(doc['runs'][side], 'cartpole_raw_random', 'steps_per_s', 1e-3, 0)}"
            f"k steps/s in {label}'s rounds"
            for side, label in (("now", "this version"), ("ref", ref))
        )
        + ".",
        "",
    ]
    if ref != TARGETS_AGAINST:  # the targets are stated against one version
        return lines
    lines += ["| target | reached | |", "|---|---:|---|"]
    for name, t in doc["targets"].items():
        lines.append(
            f"| {name.replace('_', ' ')} >= {t['target']:g} | {t['reached']:.2f} | {'met' if t['met'] else '**not met**'} |"
        )
    return lines + [""]


def _round_range(runs: list, case: str, field: str, scale: float, digits: int) -> str:
    """``lo-hi``: the range of one case's figure over a side's rounds (the host's noise)."""
    values = [scale * r[case][field] for r in runs]
    return f"{min(values):,.{digits}f}-{max(values):,.{digits}f}"


def physics_section(ref: str) -> list[str]:
    doc = _load(f"bench_physics_vs_{ref}.json")
    if doc is None:
        return []
    med = doc["median"]
    name = REFS[ref]
    lines = [
        f"### One deployment against {name}",
        "",
        f"`python scripts/bench_physics.py --against {ref} --rounds {doc['rounds']} --reps "
        f"{doc['reps']} --out results/speed/bench_physics_vs_{ref}.json`: `simulate` from launch "
        f"to both wings locked (LD, 13 m/s sidewind, one `advance` per 5 ms), CPU ms, medians of "
        f"{doc['rounds']} alternating rounds of {doc['reps']} ({_load_text(doc)}).",
        "",
        f"| deployment | this version | {name} | speed-up | rounds (this version; {name}) |",
        "|---|---:|---:|---:|---:|",
    ]
    for k in med["now"]:
        a, b = med["now"][k]["cpu_ms_median"], med["ref"][k]["cpu_ms_median"]
        spread = "; ".join(
            _round_range(doc["runs"][side], k, "cpu_ms_median", 1.0, 3) for side in ("now", "ref")
        )
        lines.append(f"| {k.replace('_', ', ')} | {a:.3f} | {b:.3f} | {b / a:.2f}x | {spread} |")
    lines += [""]
    if ref != TARGETS_AGAINST:
        return lines
    for k, t in doc["targets_cpu_ms"].items():
        lines.append(
            f"* {k.replace('_', ', ')} <= {t['target']:g} ms: {t['reached']:.3f} ms, {'met' if t['met'] else '**not met**'}"
        )
    return lines + [""]


INTERLEAVED_CASES = (
    ("single_env_random_us", "single env, random actions (us per step)"),
    ("single_env_reset_us", "single env, reset alone (us per reset)"),
    ("vector_256_serial_us_per_env_step", "vector env N = 256, serial kernel (us per env-step)"),
    ("rigid_gamma70_sw13_ms", "rigid deployment, gamma 70, 13 m/s (ms)"),
    ("k500_gamma70_sw13_ms", "k = 500 deployment, gamma 70, 13 m/s (ms)"),
    ("cartpole_us_control", "CartPole-v1 against itself: the method's noise (us per step)"),
)


def interleaved_section(ref: str) -> list[str]:
    doc = _load(f"bench_interleaved_vs_{ref}.json")
    if doc is None:
        return []
    name = REFS[ref]
    lines = [
        f"### In one process against {name}",
        "",
        f"`python scripts/bench_interleaved.py --against {ref} --pairs {doc['pairs']} --out "
        f"results/speed/bench_interleaved_vs_{ref}.json`: both versions imported in one "
        f"process ({name} as a renamed copy), each of {doc['pairs']} pairs timing one chunk of "
        "every case in both, in alternating order; CPU time, medians over the pairs; the "
        f"speed-up is {ref}'s time over this version's, per pair ({_load_text(doc)}).",
        "",
        f"| case | this version | {name} | speed-up | pairs' range |",
        "|---|---:|---:|---:|---:|",
    ]
    for key, label in INTERLEAVED_CASES:
        row = doc["summary"].get(key)
        if row is None:
            continue
        lo, hi = row["speedup_range"]
        lines.append(
            f"| {label} | {row['now_median']:.3f} | {row['ref_median']:.3f} | "
            f"{row['speedup_median']:.3f}x | {lo:.2f}-{hi:.2f} |"
        )
    return lines + [""]


def terms_section() -> list[str]:
    doc = _load("bench_physics_terms.json")
    if doc is None:
        return []
    t = doc["terms"]
    lines = [
        "### Where the time goes",
        "",
        "`python scripts/bench_physics.py --out "
        f"results/speed/bench_physics_terms.json` ({_load_text(doc)}). One assembly "
        "of M and f and one right-hand side (the assembly, the constrained solve and the "
        f"kinematics; compiled, microseconds per state over {t['n_states']} states of a "
        "deployment; each row one more term off):",
        "",
        "| model | M and f (us) | right-hand side, released / engaged (us) |",
        "|---|---:|---:|",
    ]
    rhs = t.get("derivative_us", {})
    for label, us in t["mass_forces_us"].items():
        d = rhs.get(label)
        both = "-" if d is None else f"{d['released']:.2f} / {d['engaged']:.2f}"
        lines.append(f"| {label} | {us:.2f} | {both} |")
    lines += ["", "Assemblies of M and f per env step (counted, 600 steps of `WingDeploy-v2`):", ""]
    pols = list(t["assemblies_per_env_step"])
    lines += ["| asked for by | " + " | ".join(f"{p} actions" for p in pols) + " |"]
    lines += ["|---|" + "---:|" * len(pols)]
    labels = []
    for p in pols:
        for k in t["assemblies_per_env_step"][p]["per_step"]:
            if k not in labels:
                labels.append(k)
    for k in labels:
        vals = [t["assemblies_per_env_step"][p]["per_step"].get(k, 0.0) for p in pols]
        lines.append(f"| {k} | " + " | ".join(f"{v:.2f}" for v in vals) + " |")
    tot = [t["assemblies_per_env_step"][p]["total_per_step"] for p in pols]
    lines.append("| **all** | " + " | ".join(f"**{v:.2f}**" for v in tot) + " |")
    return lines + [""] + _whole_terms(t.get("whole")) + _vector_floor(t)


def _whole_terms(whole: dict | None) -> list[str]:
    """The terms' cost of whole deployments and of the vector env's step, against the two
    targets that the physics decides (k = 500 deployment, the vector env at N = 256)."""
    if whole is None:
        return []
    lines = [
        "What the terms cost whole (the same command; one process, the rows interleaved in each "
        f"of {whole['rounds']} rounds, medians; CPU time): `simulate` from launch to both "
        f"wings locked (gamma 70, 13 m/s sidewind, {whole['deployments_per_round']} per round) "
        "and the vector env's step (N = 256, serial kernel, random actions, resets included, "
        f"{whole['vector_steps_per_round']} steps per round). Each row is another model, with "
        "trajectories of its own: the rows say what a term costs, not a speed-up on offer.",
        "",
        "| model | rigid deployment (ms) | k = 500 deployment (ms) | vector env N = 256 "
        "(us per env-step) |",
        "|---|---:|---:|---:|",
    ]
    kernel = "vector256_serial_kernel_us_per_env_step"
    if kernel in whole["median"]["full model"]:
        lines[-2] += " of it, the batch's compiled step (us) |"
        lines[-1] += "---:|"
    for label, row in whole["median"].items():
        lines.append(
            f"| {label} | {row['rigid_gamma70_sw13_ms']:.3f} | {row['k500_gamma70_sw13_ms']:.3f} "
            f"| {row['vector256_serial_us_per_env_step']:.2f} |"
            + (f" {row[kernel]:.2f} |" if kernel in row else "")
        )
    target = _vector_target()
    if target is not None:
        factor, rate, us = target
        lines += [
            "",
            "The targets in these units: k = 500 at most 3 ms; the vector env at N = 256 at "
            f"least {factor:g}x the version before the full model, which ran {rate:,.0f} env-steps "
            f"per CPU second in its table above: at most {us:.1f} us per env-step.",
        ]
    return lines + [""]


def _vector_target() -> tuple[float, float, float] | None:
    """The vector env's target in CPU per env-step, from the table against the version before
    the full model: (its factor, that version's env-steps per CPU second, the target's us per
    env-step), or None without that table."""
    ref = _load(f"bench_env_vs_{TARGETS_AGAINST}.json")
    if ref is None:
        return None
    factor = ref["targets"]["vector_256_serial_vs_ref"]["target"]
    rate = ref["median_steps_per_cpu_s"]["ref"]["vector_256_serial"]
    return factor, rate, 1e6 / (factor * rate)


def _vector_floor(t: dict) -> list[str]:
    """What the vector env's target asks of the physics: the compiled step's share of the
    vector env's step and the step's right-hand sides (counted) at their measured cost, each a
    lower bound of the step's CPU, against the target in the same units (from the table against
    before the full model)."""
    vector_target = _vector_target()
    whole = t.get("whole", {}).get("median", {}).get("full model", {})
    kernel = whole.get("vector256_serial_kernel_us_per_env_step")
    if "derivative_us" not in t or kernel is None or vector_target is None:
        return []
    target = vector_target[2]
    vector = whole["vector256_serial_us_per_env_step"]
    full, off = t["derivative_us"]["full model"], t["derivative_us"]["body flow field off"]
    rhs, rhs_off = (sum(d.values()) / len(d) for d in (full, off))
    counts = t["assemblies_per_env_step"]["random"]
    n = counts["total_per_step"]
    substeps = counts["per_step"]["RK4 stages 2-4"] / 3.0
    need = target / n
    return [
        "What the vector env's target asks of the physics (the same command): of the full "
        f"model's {vector:.1f} us per env-step above, the batch's compiled step (its call and "
        f"output arrays, timed inside the vector env) takes {kernel:.1f} us, "
        f"{kernel / target:.2f}x the target's {target:.1f} us before the Python side "
        f"({vector - kernel:.1f} us) is counted. With random actions an env step takes "
        f"{n:.2f} right-hand sides (the assembly of M and f, the constrained solve and the "
        f"kinematics), {4 * substeps:.2f} for its {substeps:.2f} RK4 sub-steps of four and the "
        "rest for its events (the located partial steps, the clutch's torque, the restarts "
        f"after an event). One costs {rhs:.2f} us of CPU, compiled, over the states of the "
        f"table's deployment (released {full['released']:.2f}, engaged "
        f"{full['engaged']:.2f}; {rhs_off:.2f} us without the body flow field): {n * rhs:.1f} "
        "us per env-step. At this count the target needs a right-hand side of at most "
        f"{need:.2f} us, {need / rhs:.2f}x today's, where one without the body flow field "
        f"costs {rhs_off:.2f} us. A policy that caused no event at all would still take four "
        f"per step, {4 * rhs:.1f} us, "
        + (
            f"and leave {target - 4 * rhs:.1f} us for the rest."
            if 4 * rhs < target
            else "itself more than the target."
        ),
        "",
    ]


def step_section() -> list[str]:
    doc = _load("bench_env_now.json")
    if doc is None or "profile_single_env" not in doc:
        return []
    p = doc["profile_single_env"]
    m = doc["machine"]
    single, cart = doc["single_env"]["raw_random"], doc["cartpole"]["raw_random"]
    lines = [
        "### The single env's step: compiled and Python",
        "",
        f"`python scripts/bench_env.py --seconds {doc['seconds_per_case']:g} --out "
        "results/speed/bench_env_now.json` (this version alone; "
        f"{_load_text(m)}): the single env with random actions ran "
        f"{single['steps_per_s']:,.0f} steps/s and CartPole-v1 {cart['steps_per_s']:,.0f} in the "
        f"same process (ratio {doc['ratios']['single_random_over_cartpole_raw']:.3f}). Its step "
        "timed by where the time goes (every call into the batch module's compiled functions "
        f"timed, resets included; {p['steps']:,} steps):",
        "",
        "| part | us per step | share |",
        "|---|---:|---:|",
        f"| compiled (the kernel and the resets' compiled parts) | {p['compiled_us_per_step']:.1f} "
        f"| {100 * p['compiled_fraction']:.0f} % |",
        f"| Python (the env, the info, the resets' Python side, the timing) | "
        f"{p['python_us_per_step']:.1f} | {100 * (1 - p['compiled_fraction']):.0f} % |",
        f"| **step** | **{p['us_per_step']:.1f}** | |",
        "",
        f"Were the Python side free, the step would be at most {1 / p['compiled_fraction']:.2f}x "
        "as fast as it is.",
        "",
    ]
    return lines


def training_section() -> list[str]:
    rows = [(n, _load(f"profile_training_{n}.json")) for n in ("now", "bb31196")]
    names = {"now": "this version", "bb31196": REFS["bb31196"]}
    rows = [(n, d) for n, d in rows if d is not None]
    if not rows:
        return []
    lines = [
        "### Training",
        "",
        "`python scripts/profile_training.py --profile-out results/speed/profile_training_now.json "
        "--out RUN --no-final-eval --quiet --no-progress-bar` (`train.py`'s defaults otherwise: "
        "PPO, 1.2M steps, 32 sub-environments, one torch thread; the other version: the same script "
        "with its checkout first on `PYTHONPATH`); the two versions ran at the same time, one "
        "core each (load average at the end "
        + " and ".join(f"{d['loadavg_end'][0]:.2f}" for _, d in rows)
        + "). The environment's time is every call into `DeploymentBatch.step`, "
        "`reset_one` and `observe` (the training VecEnv and the validations during training), "
        'after the compiled kernels were loaded; "with its Python" adds what the training '
        "VecEnv does around those calls (`step_wait` and `reset` timed whole: each "
        "sub-environment's info dict, the reset infos).",
        "",
        "| version | training (s) | steps/s | in the environment (s) | of it steps / resets (s) "
        "| share of training | with its Python |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for n, d in rows:
        calls = d["env_calls"]
        whole = d.get("whole_env_share_of_training")
        lines.append(
            f"| {names[n]} | {d['train_s']:.0f} | {d['train_steps_per_s']:,.0f} | "
            f"{d['env_in_training_s']:.1f} | {calls['step']['seconds']:.1f} / "
            f"{calls['reset_one']['seconds']:.1f} | {100 * d['env_share_of_training']:.1f} % | "
            + ("not measured" if whole is None else f"{100 * whole:.1f} %")
            + " |"
        )
    return lines + [""]


def page() -> str:
    lines = [
        "# Speed",
        "",
        "Generated by `python scripts/speed_doc.py` from the files under `results/speed/`; each",
        "section names the command that wrote its file. Every comparison is measured side by side",
        "in one run on one machine (alternating rounds), since these machines are shared and a",
        "single figure depends on the load.",
        "",
    ]
    meta = _load("machine.json")
    if meta:
        lines += [f"Machine: {meta['description']}; measured {meta['date']}.", ""]
    for ref in REFS:
        lines += env_section(ref)
    for ref in REFS:
        lines += physics_section(ref)
    for ref in REFS:
        lines += interleaved_section(ref)
    lines += terms_section()
    lines += step_section()
    lines += training_section()
    notes = RESULTS / "notes.md"
    if notes.is_file():
        lines += notes.read_text().rstrip("\n").splitlines() + [""]
    return "\n".join(lines).rstrip("\n") + "\n"


def main(argv=None) -> int:
    ap = cli.Parser(prog="scripts/speed_doc.py", description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--check",
        action="store_true",
        help="only check that the page is up to date (exit 1 if not)",
    )
    args = ap.parse_args(argv)
    text = page()
    if args.check:
        if not PAGE.is_file() or PAGE.read_text() != text:
            print(f"{PAGE} is not the page generated from {RESULTS}: run scripts/speed_doc.py")
            return 1
        return 0
    atomic_write(PAGE, text, "docs/speed.md")
    print(f"wrote {PAGE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(cli.run(main, prog="scripts/speed_doc.py"))
