"""Write ``docs/results.md`` and the README's headline tables from the files under ``results/``.

Every number of the page comes from a committed file: ``results/benchmark/<set>.json.gz`` (the
benchmark's ``--json``), ``results/headroom/<variant>.json`` (the headroom command's) and
``results/runs/<variant>/<algo>/seed<k>/`` (each training run's ``config.json`` and
``results.json``, copied from the sweep with ``--copy-runs``) and ``results/tune_<algo>_v2/``
(each algorithm's Optuna study: ``trials.csv`` and ``best.yml`` of ``scripts/tune.py``, and the
output of ``scripts/tune_rescore.py`` in ``rescore.txt``). ``scripts/results.sh`` writes them
all; ``tests/test_docs_results.py`` checks that the page and the README's block are the ones
this script generates from them.

    python scripts/results_doc.py [--copy-runs runs/sweep] [--figures] [--check]

``--figures`` also draws the learning curves (``docs/figures/learning_<variant>.png``;
matplotlib).
"""

from __future__ import annotations

import csv
import functools
import gzip
import json
import re
from pathlib import Path

import numpy as np

from agents.benchmark.compare import paired_comparison
from agents.benchmark.report import markdown_table
from agents.scenarios.seeds import SEED_RANGES
from deploy_env import cli
from deploy_env.cli import Parser
from deploy_env.files import atomic_write

ROOT = Path(__file__).resolve().parents[1]

RESULTS = ROOT / "results"
PAGE = ROOT / "docs" / "results.md"
README = ROOT / "README.md"
FIGURES = ROOT / "docs" / "figures"
START, END = "<!-- headline:start -->", "<!-- headline:end -->"

SECTIONS = (
    # (variant, env id, test set, trained on it with ten seeds)
    ("random", "WingDeploy-v2", "random-v2"),
    ("note", "WingDeployNote-v2", "note-v2"),
    ("strong", "WingDeployStrong-v2", "strong-v2"),
    ("gusty", "WingDeployGusty-v2", "gusty-v2"),
)
ENV_IDS = {v: env for v, env, _ in SECTIONS}
ALGO_NAMES = {
    "ppo": "PPO",
    "a2c": "A2C",
    "dqn": "DQN",
    "qrdqn": "QR-DQN",
    "ppo_lstm": "RecurrentPPO",
}
"""The algorithms' names in the tables (train.py's ``--algo`` -> the name in words)."""
TEST_SETS = {v: test_set for v, _, test_set in SECTIONS}


# ------------------------------------------------------------------------------ inputs
@functools.cache
def benchmark(test_set: str) -> dict | None:
    """The benchmark document of ``test_set`` (read and decompressed once; not to be
    modified)."""
    p = RESULTS / "benchmark" / f"{test_set}.json.gz"
    return json.loads(gzip.decompress(p.read_bytes())) if p.is_file() else None


def studies() -> dict[str, Path]:
    """The committed tuning studies, algorithm -> its directory (PPO first, then by name)."""
    found = {d.name[len("tune_") : -len("_v2")]: d for d in RESULTS.glob("tune_*_v2") if d.is_dir()}
    return {a: found[a] for a in sorted(found, key=lambda a: (a != "ppo", a))}


def headroom(variant: str) -> dict | None:
    p = RESULTS / "headroom" / f"{variant}.json"
    return json.loads(p.read_text()) if p.is_file() else None


def algos(variant: str) -> list[str]:
    """The algorithms with training records for ``variant`` (PPO first, then by name)."""
    root = RESULTS / "runs" / variant
    found = sorted(d.name for d in root.glob("*") if d.is_dir()) if root.is_dir() else []
    return sorted(found, key=lambda a: (a != "ppo", a))


def runs(variant: str, algo: str = "ppo") -> list[dict]:
    """The training records of ``variant``'s runs (seed order)."""
    out = []
    root = RESULTS / "runs" / variant / algo
    for d in sorted(root.glob("seed*"), key=lambda p: int(p.name[4:])):
        res = json.loads((d / "results.json").read_text())
        cfg = json.loads((d / "config.json").read_text())
        out.append({"seed": int(d.name[4:]), "results": res, "config": cfg, "dir": d})
    return out


def cpu_undercounted(run: dict) -> bool:
    """A resumed run whose record holds no training CPU of the processes before the resume
    (``resumed_cpu_seconds`` absent or 0): its CPU time counts only the processes after it."""
    return bool(run["config"].get("resumed")) and not run["results"].get("resumed_cpu_seconds")


def copy_runs(sweep: Path) -> int:
    """results/runs/<variant>/<algo>/seed<k>/{config,results}.json from a sweep directory.

    Every record is read and parsed first (ValueError naming the file if one is missing or not
    JSON, or if the sweep holds no complete run), then each is written atomically."""
    if not sweep.is_dir():
        raise ValueError(f"--copy-runs {sweep}: not a directory (a sweep's --out)")
    records = {}
    for res in sorted(sweep.glob("*/*/seed*/results.json")):
        d = res.parent
        for name in ("config.json", "results.json"):
            try:
                text = (d / name).read_text()
                json.loads(text)
            except (OSError, ValueError) as e:
                raise ValueError(f"--copy-runs: {d / name}: {e}") from None
            records[RESULTS / "runs" / d.relative_to(sweep) / name] = text
    if not records:
        raise ValueError(f"--copy-runs {sweep}: no complete run (<variant>/<algo>/seed<k>/)")
    for dest, text in records.items():
        atomic_write(dest, text, "a run's record")
    return len(records) // 2


# ------------------------------------------------------------------------------ labels
def describe(label: str) -> str:
    """A policy label of the benchmark in words."""
    if label == "best-constant":
        return "best constant"
    if label.startswith("oracle"):
        return "open-loop oracle (1-deg grid, knows the scenario)"
    kind, path = label.split(":", 1)
    algo = ALGO_NAMES.get(kind, kind)
    where = f" (trained on `{ENV_IDS[_trained_on(path)]}`)"
    if "distill" in path:
        return "distilled student of the ten seeds" + where
    if path.endswith("/best"):
        return f"{algo}, best checkpoints" + where
    return f"{algo}, final models" + where


def _trained_on(path: str) -> str:
    """The variant a learned policy's path was trained on (its directory names it)."""
    return next((v for v in ENV_IDS if f"/{v}/" in path), "random")


def sweep_run(label: str) -> tuple[str, str] | None:
    """(algorithm, variant) of a benchmark row of the sweep's runs; None for any other row
    (the constant, the oracle, the student)."""
    kind, _, path = label.partition(":")
    return (kind, _trained_on(path)) if "runs/sweep/" in path else None


def training_cpu_hours(label: str) -> float | None:
    """The training CPU-hours of a benchmark row's runs (a sweep's seeds: all of train.py's
    CPU, its validations and final comparison included); None for a row that was not trained
    by the sweep (the constant, the oracle, the student)."""
    run = sweep_run(label)
    if run is None:
        return None
    rr = runs(run[1], run[0])
    return sum(r["results"]["total_cpu_seconds"] for r in rr) / 3600 if rr else None


def _ci(value, ci, digits=3, sign=False) -> str:
    f = f"{{:{'+' if sign else ''}.{digits}f}}"
    return f"{f.format(value)} [{f.format(ci[0])}, {f.format(ci[1])}]"


def _seeds(p: dict) -> dict | None:
    """The over-seeds block of a policy with several training seeds (None for one run)."""
    return p.get("over_seeds") if len(p.get("runs", [])) > 1 else None


def _success(p: dict) -> str:
    seeds = _seeds(p)
    if seeds:
        return _ci(seeds["success_mean"]["value"], seeds["success_mean"]["ci"]) + "*"
    return _ci(p["success_rate"]["value"], p["success_rate"]["ci"])


def _return(p: dict) -> str:
    seeds = _seeds(p)
    if seeds:
        return f"{seeds['return_mean']['value']:.3f}*"
    return f"{p['metrics']['return']['mean']:.3f}"


def _mean_return(p: dict) -> float:
    seeds = _seeds(p)
    return seeds["return_mean"]["value"] if seeds else p["metrics"]["return"]["mean"]


def readme_rows(policies: list[dict]) -> list[dict]:
    """The rows of the README's headline: every non-learned row and the student, and of the
    sweep's algorithms only PPO's best checkpoints and the best other algorithm's (the highest
    mean return of the others' best-checkpoint rows); the results page has them all."""

    def algo(p):
        run = sweep_run(p["label"])
        return run[0] if run else None

    others = [
        p for p in policies if algo(p) not in (None, "ppo") and not is_final_models(p["label"])
    ]
    best_other = max(others, key=_mean_return)["label"] if others else None
    return [
        p
        for p in policies
        if not is_final_models(p["label"])
        and (algo(p) in (None, "ppo") or p["label"] == best_other)
    ]


# ------------------------------------------------------------------------------ tables
def union_success(res: dict) -> tuple[int, int]:
    """How many test scenarios at least one run of some policy completes, of how many."""
    done = None
    for runs_ in res["episodes"].values():
        for run in runs_:
            s = np.array([bool(r["success"]) for r in run])
            done = s if done is None else done | s
    return int(done.sum()), int(done.size)


def is_final_models(label: str) -> bool:
    """A benchmark label of learned runs' final models (not best checkpoints, not a student)."""
    kind, _, path = label.partition(":")
    return kind in ALGO_NAMES and not path.endswith("/best") and "distill" not in path


def ceiling(variant: str) -> float | None:
    """The ceiling's lower bound of a variant: the share of its test scenarios that at least
    one run of some benchmarked policy completes."""
    doc = benchmark(TEST_SETS[variant])
    if doc is None:
        return None
    n, m = union_success(doc["results"])
    return n / m


def headline(variant: str, compact: bool = False) -> list[str]:
    """The headline table of one variant: every policy of its benchmark, the planner's row
    from its headroom, the ceiling's lower bound (``compact``, the README's: the rows of
    :func:`readme_rows`, without the ceiling's, which its caption gives)."""
    doc = benchmark(TEST_SETS[variant])
    if doc is None:
        return []
    res = doc["results"]
    lines = [
        "| policy | runs | success [95 % CI] | return | Δ return vs best constant [95 % CI] | "
        "verdict | Δ success [95 % CI] |" + ("" if compact else " training CPU-h |"),
        "|---|---:|---|---|---|---|---|" + ("" if compact else "---:|"),
    ]
    blank = "" if compact else " - |"
    for p in readme_rows(res["policies"]) if compact else res["policies"]:
        name = describe(p["label"])
        if p["kind"] == "best-constant":
            name += f" ({p['gamma_deg']:g} deg, chosen on {res['reference']['chosen_on']['count']} validation scenarios)"
        pa = p.get("paired")
        if pa:
            d, s = pa["return_difference"], pa["success_difference"]
            delta = _ci(d["value"], d["ci"], 4, sign=True)
            verdict = pa["verdict"]
            sdelta = _ci(s["value"], s["ci"], 4, sign=True)
        else:
            delta, verdict, sdelta = "-", "reference", "-"
        runs_ = len(p.get("runs", [])) or 1
        cpu = None if compact else training_cpu_hours(p["label"])
        lines.append(
            f"| {name} | {runs_} | {_success(p)} | {_return(p)} | {delta} | {verdict} | {sdelta} |"
            + (blank if cpu is None else f" {cpu:.2f} |")
        )
    hr = headroom(variant)
    if hr and hr["variants"][0]["planner_rows"]:
        rows = hr["variants"][0]["planner_rows"]
        c, pl = rows[0], rows[-1]
        lo, hi = pl["success_ci"]
        dlo, dhi = pl["delta_ci"]
        lines.append(
            f"| clairvoyant planner (knows the wind; first {pl['episodes']} scenarios, where the "
            f"best constant completes {c['success_rate']:.3f}) | 1 | {pl['success_rate']:.3f} "
            f"[{lo:.3f}, {hi:.3f}] | {pl['mean_return']:.3f} | {pl['delta_return']:+.4f} "
            f"[{dlo:+.4f}, {dhi:+.4f}] | {pl['verdict']} | - |" + blank
        )
    if not compact:
        lines.append(
            f"| ceiling's lower bound: completed by at least one run above | - | "
            f"{ceiling(variant):.3f} | - | - | - | - |" + blank
        )
    return lines


def paired_lines(variant: str) -> list[str]:
    """The paired verdicts a reader asks next: the learned rows against the oracle, the best
    other algorithm's best checkpoints and the student against PPO's best checkpoints."""
    doc = benchmark(TEST_SETS[variant])
    if doc is None:
        return []
    eps = doc["results"]["episodes"]
    labels = [p["label"] for p in doc["results"]["policies"]]
    learned = [x for x in labels if x.split(":", 1)[0] in ALGO_NAMES]
    out = []

    def line(first, second):
        r = paired_comparison(eps, first, second, reps=2000, seed=0)
        (d, dci, v), (s, sci, sv) = r["return"], r["success"]
        out.append(
            f"* {describe(first)} minus {describe(second)}: return {_ci(d, dci, 4, True)} "
            f"({v}), success {_ci(s, sci, 4, True)} ({sv})."
        )

    if "oracle" in labels:
        for x in learned:
            line(x, "oracle")
    ppo_best = [x for x in learned if sweep_run(x) == ("ppo", variant) and x.endswith("/best")]
    if ppo_best:
        kept = {p["label"] for p in readme_rows(doc["results"]["policies"])}
        for x in learned:
            other = x in kept and sweep_run(x) is not None and sweep_run(x)[0] != "ppo"
            if other or "distill" in x:
                line(x, ppo_best[0])
    return out


def runs_table(variant: str, algo: str = "ppo") -> list[str]:
    rr = runs(variant, algo)
    if not rr:
        return []
    lines = [
        "| seed | timesteps | best checkpoint (step) | its validation return | validation "
        "success | training CPU s | run CPU s |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rr:
        res = r["results"]
        best = next(e for e in res["validation_history"] if e["step"] == res["best_step"])
        lines.append(
            f"| {r['seed']} | {res['num_timesteps']:,} | {res['best_step']:,} | "
            f"{res['best_val_return']:.3f} | {best['success_rate']:.3f} | "
            f"{res['train_cpu_seconds']:.0f} | {res['total_cpu_seconds']:.0f} |"
        )
    cpu = sum(r["results"]["total_cpu_seconds"] for r in rr)
    lines += ["", f"{len(rr)} runs, {cpu / 3600:.2f} CPU-hours in all."]
    short = [str(r["seed"]) for r in rr if cpu_undercounted(r)]
    if short:
        lines[-1] += (
            f" Seed{'s' if len(short) > 1 else ''} {', '.join(short)} resumed from a checkpoint "
            "whose record did not carry the training CPU before it: "
            f"{'their' if len(short) > 1 else 'its'} CPU seconds, and the total, are lower bounds."
        )
    return lines


def learning_curves(variant: str, algo: str = "ppo") -> tuple | None:
    """Validation success against environment steps: steps, mean, 95 % bootstrap interval
    over the seeds (2000 resamples, seed 0)."""
    rr = runs(variant, algo)
    if len(rr) < 2:
        return None
    steps = np.array([e["step"] for e in rr[0]["results"]["validation_history"]])
    curves = np.array([[e["success_rate"] for e in r["results"]["validation_history"]] for r in rr])
    rng = np.random.default_rng(0)
    idx = rng.integers(0, len(rr), size=(2000, len(rr)))
    boot = curves[idx].mean(axis=1)
    return steps, curves.mean(axis=0), np.percentile(boot, [2.5, 97.5], axis=0)


def profile_scores(variant: str) -> dict:
    """Per policy of the variant's benchmark: the (runs x scenarios) matrix of returns, the
    scores of rliable's performance profile."""
    doc = benchmark(TEST_SETS[variant])
    if doc is None:
        return {}
    out = {}
    for p in doc["results"]["policies"]:
        runs_ = doc["results"]["episodes"][p["label"]]
        out[describe(p["label"])] = np.array([[r["return"] for r in run] for run in runs_])
    return out


def draw_profile(variant: str, env_id: str, plt) -> Path | None:
    """rliable's performance profile of the variant's benchmark: the fraction of (run,
    scenario) pairs whose return exceeds tau, with its stratified-bootstrap interval."""
    from rliable import library as rly
    from rliable import plot_utils

    scores = profile_scores(variant)
    if not scores:
        return None
    taus = np.linspace(3.0, 5.5, 51)  # a success scores about 4-5.2, a failure below -5
    # rliable's bootstrap draws from NumPy's global generator: seeded here (and restored), so
    # the same results draw the same figure
    state = np.random.get_state()  # noqa: NPY002  (rliable takes no Generator)
    np.random.seed(0)  # noqa: NPY002
    try:
        profiles, cis = rly.create_performance_profile(scores, taus, reps=2000)
    finally:
        np.random.set_state(state)  # noqa: NPY002
    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    plot_utils.plot_performance_profiles(
        profiles, taus, performance_profile_cis=cis, ax=ax,
        colors=dict(zip(scores, [f"C{i}" for i in range(len(scores))], strict=True)), xlabel="return ($\\tau$)",
        ylabel="fraction with return $> \\tau$",
    )  # fmt: skip
    ax.set_title(
        f"{env_id}: performance profile ({next(iter(scores.values())).shape[1]} scenarios)"
    )
    handles = [plt.Line2D([], [], color=c) for c in [f"C{i}" for i in range(len(scores))]]
    ax.legend(handles, list(scores), loc="lower left", fontsize=7)
    fig.tight_layout()
    path = FIGURES / f"profile_{variant}.png"
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)
    return path


def draw_figures() -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for variant, env_id, _ in SECTIONS:
        curves = {a: learning_curves(variant, a) for a in algos(variant)}
        curves = {a: lc for a, lc in curves.items() if lc is not None}
        if not curves:
            continue
        fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
        for i, (algo, (steps, mean, (lo, hi))) in enumerate(curves.items()):
            name = ALGO_NAMES.get(algo, algo)
            band = "95 % bootstrap interval" if len(curves) == 1 else None
            ax.plot(steps, mean, color=f"C{i}", label=f"{name}, mean over seeds")
            ax.fill_between(steps, lo, hi, color=f"C{i}", alpha=0.25, label=band)
        ax.set_xlabel("environment steps")
        ax.set_ylabel("validation success rate")
        seeds = sorted({len(runs(variant, a)) for a in curves})
        ax.set_title(f"{env_id}: {'/'.join(map(str, seeds))} training seeds")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right")
        fig.tight_layout()
        FIGURES.mkdir(parents=True, exist_ok=True)
        path = FIGURES / f"learning_{variant}.png"
        fig.savefig(path, metadata={"Software": None})
        plt.close(fig)
        written.append(path)
        profile = draw_profile(variant, env_id, plt)
        if profile is not None:
            written.append(profile)
    return written


# ------------------------------------------------------------------------------ documents
def _sci(x: int) -> str:
    return "0" if x == 0 else f"{x:.4g}".replace("e+0", "e").replace("e+", "e")


def seeds_table() -> list[str]:
    lines = ["| range | seeds |", "|---|---|"]
    for name, (lo, hi) in SEED_RANGES.items():
        lines.append(f"| {name} | [{_sci(lo)}, {_sci(hi)}) |")
    return lines


def readme_block() -> str:
    lines = [START, ""]
    for variant, env_id, test_set in SECTIONS:
        rows = headline(variant, compact=True)
        if not rows:
            continue
        n = benchmark(test_set)["results"]["scenario_set"]["count"]
        lines += [
            f"`{env_id}`, the first {n} scenarios of `{test_set}` (ceiling's lower bound: "
            f"{ceiling(variant):.3f} completed by at least one run):",
            "",
            *rows,
            "",
        ]
    lines += [
        "(`*`: over the training seeds, stratified bootstrap over seeds and scenarios. A learned "
        "policy *wins* only where the paired interval of its per-scenario return difference "
        "against the best constant lies above 0.) Every table (the final models' rows too), the "
        "commands, the training runs and the learning curves: [docs/results.md](docs/results.md).",
        "",
        END,
    ]
    return "\n".join(lines)


def machine_lines() -> list[str]:
    """The machines the committed files were made on, as their own records give them: each
    training run's ``config.json`` (``versions``) and each benchmark's ``meta``."""
    machines: dict[tuple, int] = {}
    for variant in sorted(ENV_IDS):
        for algo in sorted(algos(variant)):
            for run in runs(variant, algo):
                v = run["config"].get("versions", {})
                key = (v.get("cpus"), v.get("platform"), v.get("python"), v.get("torch"))
                machines[key] = machines.get(key, 0) + 1
    benches: dict[tuple, int] = {}
    for test_set in TEST_SETS.values():
        doc = benchmark(test_set)
        if doc is not None:
            m = doc["meta"]
            key = (m.get("cpus"), m["versions"].get("python"), m["versions"].get("torch"))
            benches[key] = benches.get(key, 0) + 1
    if not machines and not benches:
        return []
    parts = [
        f"{n} training runs on {c} CPUs, {plat}, Python {py}, torch {tv}"
        for (c, plat, py, tv), n in machines.items()
    ] + [
        f"{n} benchmark{'s' if n != 1 else ''} on {c} CPUs, Python {py}, torch {tv}"
        for (c, py, tv), n in benches.items()
    ]
    return ["Machine, from the files' own records: " + "; ".join(parts) + ".", ""]


def page() -> str:
    out = [
        "# Results",
        "",
        "Generated by `python scripts/results_doc.py` from the files under `results/`; "
        "`scripts/results.sh` regenerates those files from nothing (the training sweep, the "
        "distillation, the benchmark of each variant, the headroom tables), two jobs at a time. "
        "A learned policy *wins* only where the paired 95 % interval of its per-scenario "
        "return difference against the best constant lies above 0; the best constant is the "
        "best mean return of the 1-deg grid 0..120 deg on the variant's validation scenarios "
        "(ties: the smaller gamma). Training, validation and test scenarios never share seeds "
        "(`agents/scenarios/seeds.py`):",
        "",
        *seeds_table(),
        "",
        "Torch's CPU kernels differ across processors, so the same command trains a different "
        "policy on another machine; compare distributions over seeds, not single runs.",
        "",
        *machine_lines(),
        *tuning_section(),
    ]
    for variant, env_id, test_set in SECTIONS:
        doc = benchmark(test_set)
        hr = headroom(variant)
        rr = runs(variant)
        if doc is None and hr is None and not rr:
            continue
        out += [f"## `{env_id}`", ""]
        if doc is not None:
            meta = doc["meta"]
            out += [
                "### Headline",
                "",
                *headline(variant),
                "",
                "Training CPU-h: the CPU time of all the row's train.py runs (training, their "
                "validations and final comparison); a best-checkpoint row and its final-model row "
                "are the same runs.",
                "",
                *paired_lines(variant),
                "",
                "### The benchmark",
                "",
                f"`python -m agents.benchmark {benchmark_command(meta['argv'], TEST_SETS[variant])}` "
                f"({meta['elapsed_s'] / 60:.1f} min on {meta['workers']} "
                f"worker{'s' if meta['workers'] != 1 else ''}; "
                f"{meta['unit_seconds'] / 3600:.2f} h in the test set's units, the validation sweep of "
                "the constant besides):",
                "",
                markdown_table(doc["results"]),
            ]
        if hr is not None:
            from agents.benchmark.headroom import markdown

            out += ["### Headroom", "", markdown(hr["variants"], hr["command"].strip()), ""]
        if rr:
            for algo in algos(variant):
                out += training_runs(variant, algo)
            if len(rr) > 1:
                out += [
                    f"![validation success against environment steps](figures/learning_{variant}.png)",
                    "",
                ]
        if doc is not None:
            out += [
                "rliable's performance profile of the benchmark (the fraction of (run, scenario) "
                "pairs whose return exceeds tau; stratified bootstrap interval):",
                "",
                f"![performance profile](figures/profile_{variant}.png)",
                "",
            ]
    return "\n".join(out).rstrip() + "\n"


def training_runs(variant: str, algo: str) -> list[str]:
    """The section of one algorithm's training runs of a variant: the sweep's command and the
    table of its runs."""
    rr = runs(variant, algo)
    if not rr:
        return []
    cfg = rr[0]["config"]
    flag = "" if algo == "ppo" else f" --algo {algo}"
    title = (
        "### Training runs" if algo == "ppo" else f"### Training runs: {ALGO_NAMES.get(algo, algo)}"
    )
    return [
        title,
        "",
        f"`python -m agents.training.sweep --algos {algo} --variants {variant} --seeds "
        f"{rr[0]['seed']}-{rr[-1]['seed']} --out runs/sweep` (each run `python train.py "
        f"--variant {variant}{flag} --seed K`: {cfg['hyperparameters']['n_timesteps']:,.0f} "
        f"steps on {cfg['hyperparameters']['n_envs']} sub-environments, the checkpoint "
        f"chosen on {cfg['args']['val_episodes']} validation scenarios):",
        "",
        *runs_table(variant, algo),
        "",
    ]


RESCORED = re.compile(
    r"trial +(\d+) \((\w+)\): study value (\S+), fresh (\S+), vs best constant (\S+) "
    r"\[(\S+), (\S+)\](?:, vs defaults (\S+) \[(\S+), (\S+)\])?"
)


def study_row(algo: str, d: Path) -> str:
    """One algorithm's row of the tuning table, from its study's files."""
    with open(d / "trials.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    states = [r["state"] for r in rows]
    best = max((r for r in rows if r["state"] == "complete"), key=lambda r: float(r["value"]))
    default = next((r for r in rows if r["source"] == "defaults"), None)
    hours = sum(float(r["seconds"]) for r in rows) / 3600
    counts = " / ".join(str(states.count(s)) for s in ("complete", "pruned", "fail"))
    cells = [
        ALGO_NAMES.get(algo, algo),
        counts,
        f"{hours:.2f}",
        f"{float(default['value']):.3f}" if default else "-",
        f"{best['trial']}: {float(best['value']):.3f}",
        f"{float(best['value']) - float(default['value']):+.3f}" if default else "-",
    ]
    fresh = {}
    if (d / "rescore.txt").is_file():
        for m in RESCORED.finditer((d / "rescore.txt").read_text()):
            fresh[m.group(1)] = m.groups()
    if best["trial"] in fresh:
        g = fresh[best["trial"]]
        cells.append(f"{float(g[3]):.3f}")
        cells.append(f"{g[4]} [{g[5]}, {g[6]}]")
        cells.append(f"{g[7]} [{g[8]}, {g[9]}]" if g[7] else "-")
    else:
        cells += ["-", "-", "-"]
    return "| " + " | ".join(cells) + " |"


def tuning_section() -> list[str]:
    """Every algorithm's study: the protocol (one for all) and a row per algorithm."""
    found = studies()
    if not found:
        return []
    return [
        "## Hyperparameters: every algorithm tuned alike",
        "",
        "Each algorithm's values (`agents/hyperparams/<algo>.yml`, where the study's numbers "
        "are written beside them) come from an Optuna study of the same budget: "
        "`python scripts/tune.py --algo ALGO --trials 20 --total-trials 20 --timesteps 300000 "
        "--reports 6 --val-episodes 200 --seed 0 --prune-startup 5 --prune-warmup 3 --storage "
        "runs/tune_ALGO_v2/study.journal --study-name tune_ALGO_v2 --out runs/tune_ALGO_v2`: "
        "TPE sampler, median pruner, the YAML's values before the study enqueued as trial 0; a "
        "trial trains 300,000 steps (seed 0) and its value is the best of its validations' mean "
        "returns on the first 200 `validation-random-v2` scenarios. That maximum is biased "
        "upwards, so `python scripts/tune_rescore.py --out runs/tune_ALGO_v2` scores each "
        "completed trial's best model again on validation scenarios 200..1199 (paired 95 % "
        "intervals).",
        "",
        "| algorithm | trials (complete / pruned / failed) | trials' wall-clock (h) | "
        "defaults' value | best trial: value | best - defaults | best, re-scored | "
        "re-scored vs best constant | re-scored vs defaults |",
        "|---|---|---:|---:|---|---:|---:|---|---|",
        *(study_row(a, d) for a, d in found.items()),
        "",
        "The PPO study ran before the mirror-invariant network and with narrower training "
        "winds (`agents/hyperparams/ppo.yml` says what was kept of it); the others ran on "
        "`WingDeploy-v2` as it is, each in its algorithm's space (`agents/training/tuning.py`).",
        "",
    ]


def _quote(arg: str) -> str:
    return f'"{arg}"' if any(c in arg for c in "*?[ ") else arg


def benchmark_command(argv: list[str], test_set: str) -> str:
    """The arguments of the benchmark run that wrote ``test_set``'s document, its ``--json``
    given as the committed file (a run may have written elsewhere first, then been copied)."""
    args = list(argv[1:])
    for i, a in enumerate(args[:-1]):
        if a == "--json":
            args[i + 1] = f"results/benchmark/{test_set}.json.gz"
    return " ".join(_quote(a) for a in args)


def readme_text() -> str:
    text = README.read_text()
    if START not in text or END not in text:
        raise SystemExit(f"{README}: no {START} ... {END} block")
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    return head + readme_block() + tail


def main(argv=None) -> int:
    ap = Parser(prog="python scripts/results_doc.py", description=__doc__)
    ap.add_argument("--copy-runs", type=Path, help="a sweep directory to copy the records from")
    ap.add_argument("--figures", action="store_true", help="also draw the learning curves")
    ap.add_argument("--check", action="store_true", help="exit 1 if a document differs")
    args = ap.parse_args(argv)
    if args.check and args.copy_runs:
        ap.error("--check compares the documents with the committed records; --copy-runs writes")
    if args.copy_runs:
        print(f"copied {copy_runs(args.copy_runs)} runs' records into {RESULTS / 'runs'}")
    text, readme = page(), readme_text()
    if args.check:
        stale = [p for p, t in ((PAGE, text), (README, readme)) if p.read_text() != t]
        for p in stale:
            print(f"{p} is not the generated one: run python scripts/results_doc.py")
        return 1 if stale else 0
    atomic_write(PAGE, text, "docs/results.md")
    atomic_write(README, readme, "README.md")
    if args.figures:
        for p in draw_figures():
            print(f"wrote {p}")
    print(f"wrote {PAGE} and the headline block of {README}")
    return 0


if __name__ == "__main__":
    raise SystemExit(cli.run(main, prog="python scripts/results_doc.py"))
