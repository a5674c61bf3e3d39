"""``python -m agents.benchmark``: check every input, run the validation phase and the test
phase, write the outputs (see :mod:`agents.benchmark` for the command line)."""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from agents import stats
from agents.benchmark import constant_cache
from agents.benchmark.analysis import analyze, best_listed_fixed
from agents.benchmark.executors import collect, default_workers, execute, make_units
from agents.benchmark.report import (
    README_START,
    clean,
    episodes_csv,
    markdown_table,
    summary_csv,
    update_readme,
)
from agents.benchmark.specs import (
    BEST_LABEL,
    BenchmarkError,
    PolicySpec,
    best_constant_spec,
    input_paths,
    parse_policies,
    prepare_learned,
)
from agents.cliutil import add_bootstrap_arguments, check_env_kwargs
from agents.evaluation import scenario_options, summarize
from agents.policies.fixed_gamma import GAMMA0_DEG, gamma_grid
from agents.policies.search.oracle import CONSTANT_STEP_DEG, TIE_BREAK, constant_choice
from agents.scenarios import (
    ScenarioSet,
    env_kwargs_for,
    scenario_digest,
    scenario_set,
    validation_set_for,
)
from deploy_env.cli import (
    CLIError,
    Parser,
    float_in,
    int_in,
    interrupted,
    sigterm_as_interrupt,
)
from deploy_env.files import OutputPathError
from deploy_env.files import check_outputs as check_output_files
from deploy_env.outputs import StagedOutputs

FORMAT = "deploy-env-benchmark"
FORMAT_VERSION = 2
PROG = "python -m agents.benchmark"


def scenario_count(text: str) -> int:
    """An argparse type of ``--episodes`` / ``--validation-episodes``: an integer (its range,
    [1, the set's size], is checked when the scenario set is read: :func:`plan`); else the
    one-line error."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be an integer in [1, N], N the number of scenarios of the set, got {text!r}"
        ) from None


def build_parser() -> argparse.ArgumentParser:
    ap = Parser(
        prog=PROG,
        description="Benchmark the best constant gamma (chosen on a validation set), fixed "
        "gammas, the oracle and learned policies of WingDeploy-v2 on a test scenario set.",
        epilog="Example: python -m agents.benchmark --policies fixed:0,30,45,60,70,90,120 "
        "oracle --scenarios random-v2 --json results/benchmark.json "
        "--markdown results/benchmark.md",
    )
    ap.add_argument(
        "--policies",
        nargs="+",
        required=True,
        metavar="SPEC",
        help="fixed:G1,G2,... | oracle[:STEP] | ALGO:RUN_DIR[,RUN_DIR] (globs: ppo:runs/seed*); "
        "the best constant gamma is always benchmarked, as the reference",
    )
    ap.add_argument("--scenarios", default="random-v2", help="test set name or CSV/JSON file")
    ap.add_argument(
        "--episodes",
        type=scenario_count,
        default=None,
        help="first N scenarios, N in [1, the set's size] (default all)",
    )
    ap.add_argument(
        "--validation",
        default=None,
        metavar="SET",
        help="where the best constant gamma is chosen (default: the test set's validation set, "
        "validation-random-v2 for a file)",
    )
    ap.add_argument(
        "--validation-episodes",
        type=scenario_count,
        default=None,
        help="first N validation scenarios, N in [1, the set's size] (default all)",
    )
    ap.add_argument(
        "--oracle-step",
        type=float_in(0.0, GAMMA0_DEG, "deg", lo_open=True),
        default=1.0,
        help=f"the gamma grid of 'oracle' (deg), in (0, {GAMMA0_DEG:g}] (1)",
    )
    ap.add_argument(
        "--env-kwargs",
        default=None,
        help="JSON dict of environment arguments (default: those the --scenarios set is meant "
        'to run under: {"variant": "WingDeployNote"} for note-v2, {} for the others and files)',
    )
    ap.add_argument(
        "--json",
        required=True,
        metavar="OUT.json",
        help="the results (gzip-compressed: OUT.json.gz)",
    )
    ap.add_argument("--csv", metavar="OUT.csv", help="per-policy summary table")
    ap.add_argument("--episodes-csv", metavar="OUT.csv", help="one row per episode")
    ap.add_argument("--markdown", metavar="OUT.md", help="results table")
    ap.add_argument("--readme", metavar="README.md", help=f"replace its {README_START} block")
    ap.add_argument("--plots", metavar="DIR", help="write the figures (PNG) here")
    ap.add_argument("--executor", choices=("process", "serial", "ray"), default=None)
    ap.add_argument(
        "--workers", type=int_in(1), default=None, help="in [1, inf) (default: every core)"
    )
    ap.add_argument(
        "--ray",
        metavar="ADDRESS",
        default=None,
        help="run on Ray: 'auto' (running cluster), 'local' (start one here) or ray://host:port",
    )
    ap.add_argument(
        "--shard-episodes",
        type=int_in(1),
        default=256,
        help="episodes per unit of work, in [1, inf) (256)",
    )
    ap.add_argument(
        "--slots", type=int_in(1), default=64, help="episodes stepped side by side (64)"
    )
    ap.add_argument("--stats-backend", choices=("auto", "rliable", "scipy"), default="auto")
    add_bootstrap_arguments(ap)
    ap.add_argument(
        "--confidence",
        type=float,
        default=0.95,
        help="of the intervals, in [0.5, 1) (0.95)",
    )
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument(
        "--no-cache",
        action="store_true",
        help="choose the best constant anew, without reading or writing the on-disk cache "
        "(default: reuse the choice for the same validation scenarios, environment arguments "
        "and code)",
    )
    return ap


@dataclass
class Plan:
    policies: list
    sset: ScenarioSet
    scenarios: list
    validation: ScenarioSet
    val_scenarios: list
    env_kwargs: dict
    executor: str
    workers: int
    ray_address: str | None
    backend: str
    args: argparse.Namespace


def _first(sset: ScenarioSet, n, flag: str) -> list:
    scenarios = sset.scenarios
    if n is None:
        return scenarios
    if not 1 <= n <= len(scenarios):
        raise BenchmarkError(
            f"{flag} must be in [1, {len(scenarios)}] ({sset.name} has {len(scenarios)} "
            f"scenarios), got {n}"
        )
    return scenarios[:n]


def _load_set(name: str, flag: str, cfg) -> ScenarioSet:
    from deploy_env.envs.batch import validate_options

    try:
        sset = scenario_set(name)
    except (OSError, ValueError) as e:
        raise BenchmarkError(f"{flag}: {e}") from None
    for k, s in enumerate(sset.scenarios):
        try:
            validate_options(scenario_options(s), cfg)
        except (TypeError, ValueError) as e:
            raise BenchmarkError(f"{flag}: scenario {k} under --env-kwargs: {e}") from None
    return sset


def probe_output(path: Path, what: str) -> None:
    """BenchmarkError unless a file can be created beside ``path`` (probed in the nearest
    existing ancestor with a temporary file, removed at once): /proc or a read-only mount
    pass ``os.access`` as root but refuse the write."""
    import tempfile

    anc = path.parent
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    try:
        fd, tmp = tempfile.mkstemp(dir=anc, prefix=".benchmark-probe.")
        os.close(fd)
        os.unlink(tmp)
    except OSError as e:
        raise BenchmarkError(f"{what} {path}: cannot write in {anc}: {e.strerror or e}") from None


def input_files(args, policies=()) -> list[tuple[str, str]]:
    """What the run reads, that no output may replace: the scenario files and the policies'
    runs, each learned policy's whole run directory (``RUN`` of ``ppo:RUN/best``) included
    (:func:`agents.benchmark.specs.input_paths`)."""
    sets = (("--scenarios", args.scenarios), ("--validation", args.validation))
    found = [(flag, name) for flag, name in sets if name and os.path.exists(name)]
    return found + input_paths(policies)


def check_outputs(args, inputs=()) -> None:
    """Every output path by the one rule of :func:`deploy_env.files.check_outputs` (not an
    input, not a link, not in a linked directory, no two alike), then probed."""
    from agents.benchmark.plots import PLOT_FILES

    outputs = [
        (args.json, "--json"),
        (args.csv, "--csv"),
        (args.episodes_csv, "--episodes-csv"),
        (args.markdown, "--markdown"),
    ]
    try:
        plots = []
        if args.plots:
            plots = [("--plots", Path(args.plots) / n) for n in PLOT_FILES]
        check_output_files(
            [(what, path) for path, what in outputs] + [("--readme", args.readme)] + plots,
            inputs,
            dirs=[("--plots", args.plots)],
        )
        for path, what in outputs:
            if path:
                probe_output(Path(path), what)
        if args.plots:
            probe_output(Path(args.plots) / PLOT_FILES[0], "--plots")
    except OutputPathError as e:
        raise BenchmarkError(str(e)) from None
    if args.readme:
        if not os.path.isfile(args.readme):
            raise BenchmarkError(f"--readme {args.readme}: not found")
        update_readme(Path(args.readme).read_text(), "", args.readme)


def plan(args: argparse.Namespace) -> Plan:
    """Check every input; BenchmarkError (with a clear message) before any work."""
    from deploy_env.envs.batch import make_config

    try:
        given = (
            env_kwargs_for(args.scenarios)
            if args.env_kwargs is None
            else _json_arg(args.env_kwargs)
        )
        env_kwargs = check_env_kwargs(given, "--env-kwargs")
    except CLIError as e:
        raise BenchmarkError(str(e)) from None
    cfg = make_config(**env_kwargs)
    sset = _load_set(args.scenarios, "--scenarios", cfg)
    scenarios = _first(sset, args.episodes, "--episodes")
    validation = _load_set(args.validation or validation_set_for(sset.name), "--validation", cfg)
    val_scenarios = _first(validation, args.validation_episodes, "--validation-episodes")
    shared = {s["seed"] for s in scenarios} & {s["seed"] for s in val_scenarios}
    if shared:
        raise BenchmarkError(
            f"--validation {validation.name} shares {len(shared)} scenario seed(s) with "
            f"--scenarios {sset.name} (e.g. {min(shared)}): choose the constant elsewhere"
        )
    if not (math.isfinite(args.confidence) and 0.5 <= args.confidence < 1.0):
        raise BenchmarkError(f"--confidence must be in [0.5, 1), got {args.confidence}")
    for name in ("shard_episodes", "slots"):
        if getattr(args, name) < 1:
            raise BenchmarkError(
                f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}"
            )
    if args.workers is not None and args.workers < 1:
        raise BenchmarkError(f"--workers must be >= 1, got {args.workers}")
    policies = parse_policies(args.policies, args.oracle_step)
    if any(p.label == BEST_LABEL for p in policies):
        raise BenchmarkError(f"policy label {BEST_LABEL!r} is reserved for the reference")
    check_outputs(args, input_files(args, policies))
    if args.plots:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise BenchmarkError(
                "--plots needs matplotlib (pip install 'deploy-env[plots]')"
            ) from None
    executor = args.executor or ("ray" if args.ray else "process")
    if args.ray and executor != "ray":
        raise BenchmarkError(f"--ray given with --executor {executor}")
    if executor == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise BenchmarkError(
                "--ray / --executor ray need Ray: pip install 'deploy-env[ray]'"
            ) from None
    try:
        backend = stats.resolve_backend(args.stats_backend)
    except ValueError as e:
        raise BenchmarkError(str(e)) from None
    policies = prepare_learned(policies, env_kwargs)
    return Plan(
        policies,
        sset,
        scenarios,
        validation,
        val_scenarios,
        env_kwargs,
        executor,
        int(args.workers or default_workers()),
        (args.ray or "local") if executor == "ray" else None,
        backend,
        args,
    )


def _json_arg(text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise BenchmarkError(f"--env-kwargs is not valid JSON: {e}") from None


def _set_block(sset: ScenarioSet, scenarios: list) -> dict:
    return {
        "name": sset.name,
        "version": sset.version,
        "source": sset.source,
        "count": len(scenarios),
        "total": len(sset),
        "sha256": scenario_digest(scenarios),
    }


def choose_constant(pl: Plan, units_args: dict, run_args: dict) -> tuple[dict, list, dict]:
    """The validation phase: every gamma of the 1-deg grid on the validation scenarios, then
    the best mean return (:func:`agents.policies.search.oracle.constant_choice`); the choice is
    read from and kept in the on-disk cache (constant_cache.py) unless ``--no-cache``.  Returns
    (choice, the validation runs, the cache's record)."""
    chosen_on = _set_block(pl.validation, pl.val_scenarios)
    key = None
    if not getattr(pl.args, "no_cache", False):
        key = constant_cache.cache_key(chosen_on["sha256"], pl.env_kwargs, CONSTANT_STEP_DEG)
        cached = constant_cache.load(key)
        if cached is not None:
            path = constant_cache.cache_dir() / f"{key}.json"
            print(
                f"best constant: {cached['gamma_deg']:g} deg, from the cache ({path}; same "
                "validation scenarios, environment arguments and code; --no-cache recomputes)",
                file=sys.stderr,
            )
            return cached | {"chosen_on": chosen_on}, [], {"status": "hit", "path": str(path)}
    grid = gamma_grid(CONSTANT_STEP_DEG)
    sweep = PolicySpec("validation-sweep", "sweep", {"step": CONSTANT_STEP_DEG})
    units = make_units([sweep], pl.val_scenarios, pl.env_kwargs, **units_args)
    raw = execute(units, pl.executor, desc="validation", **run_args)
    flat = collect([sweep], units, raw)[sweep.label][0]  # scenario-major
    n, g = len(pl.val_scenarios), len(grid)
    table = [[flat[k * g + j] for k in range(n)] for j in range(g)]
    choice = constant_choice(grid, table)
    record = {"status": "off"}
    if key is not None:
        path = constant_cache.store(key, choice)
        record = {"status": "stored" if path else "not writable", "path": str(path)}
    return choice | {"chosen_on": chosen_on}, raw, record


def run(pl: Plan) -> dict:
    """Run a checked plan; the full document ``{"results": ..., "meta": ...}`` (not written)."""
    args = pl.args
    t0 = time.time()
    units_args = {"shard_episodes": args.shard_episodes, "slots": args.slots}
    run_args = {
        "workers": pl.workers,
        "ray_address": pl.ray_address,
        "progress": not args.no_progress,
    }
    choice, val_raw, cache_record = choose_constant(pl, units_args, run_args)
    policies = [best_constant_spec(choice["gamma_deg"], choice["chosen_on"]), *pl.policies]
    units = make_units(policies, pl.scenarios, pl.env_kwargs, **units_args)
    raw = execute(units, pl.executor, **run_args)
    episodes = collect(policies, units, raw)
    summaries = analyze(
        policies,
        episodes,
        backend=pl.backend,
        reference=BEST_LABEL,
        confidence=args.confidence,
        reps=args.bootstrap_reps,
        seed=args.bootstrap_seed,
    )
    listed = best_listed_fixed(
        policies, {p.label: summarize(episodes[p.label][0]) for p in policies if p.kind == "fixed"}
    )
    results = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "scenario_set": _set_block(pl.sset, pl.scenarios),
        "env_kwargs": pl.env_kwargs,
        "oracle_step_deg": args.oracle_step,
        "statistics": {
            "backend": pl.backend,
            "confidence": args.confidence,
            "reps": args.bootstrap_reps,
            "seed": args.bootstrap_seed,
            "bootstrap": "percentile",
            "success_interval": "wilson",
            "paired": "bootstrap over scenarios (and runs) of the return difference",
            "tie_break": TIE_BREAK,
        },
        "reference": {
            k: choice[k]
            for k in (
                "gamma_deg",
                "mean_return",
                "success_rate",
                "grid",
                "returns",
                "tie_break",
                "chosen_on",
            )
        },
        "best_fixed": listed,
        "policies": summaries,
        "scenarios": pl.scenarios,
        "episodes": episodes,
    }
    n_episodes = sum(u["episodes"] for u in units) + sum(r["episodes"] for r in val_raw)
    elapsed = time.time() - t0
    meta = {
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "argv": list(sys.argv),
        "executor": pl.executor,
        "workers": pl.workers,
        "ray_address": pl.ray_address,
        "units": len(units),
        "episodes_run": n_episodes,
        "elapsed_s": elapsed,
        "episodes_per_s": n_episodes / elapsed if elapsed > 0 else None,
        "unit_seconds": sum(r["seconds"] for r in raw),
        "best_constant_cache": cache_record,
        "host": platform.node(),
        "cpus": default_workers(),
        "versions": _versions(),
    }
    return clean({"results": results, "meta": meta})


def _versions() -> dict:
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for name in ("deploy-env", "numpy", "scipy", "numba", "rliable", "ray", "torch"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            pass
    return out


def json_bytes(doc: dict, path) -> bytes:
    """The ``--json`` document's bytes: gzip-compressed (reproducibly: no name, no time) when
    ``path`` ends in ``.gz``."""
    data = (json.dumps(doc, indent=1, allow_nan=False) + "\n").encode()
    if str(path).endswith(".gz"):
        import gzip

        return gzip.compress(data, compresslevel=9, mtime=0)
    return data


def write_outputs(doc: dict, args: argparse.Namespace) -> list[str]:
    """Every output, all or nothing (:class:`~deploy_env.outputs.StagedOutputs`): each
    written to a temporary file beside it, then all moved into place (the JSON last: it marks
    a finished run); on a failure or an interruption nothing is left, not even a directory
    made for them."""
    with StagedOutputs() as out:
        stage_outputs(doc, args, out)
    return [str(p) for p in out.targets]


def stage_outputs(doc: dict, args: argparse.Namespace, out: StagedOutputs) -> None:
    """Write every output of ``args`` to ``out`` (staged, not yet in place)."""
    results = doc["results"]
    table = markdown_table(results)
    if args.plots:
        from agents.benchmark.plots import stage_plots

        stage_plots(results, args.plots, out, "--plots")
    for path, what, text in (
        (args.csv, "--csv", lambda: summary_csv(results)),
        (args.episodes_csv, "--episodes-csv", lambda: episodes_csv(results)),
        (args.markdown, "--markdown", lambda: table),
        (
            args.readme,
            "--readme",
            lambda: update_readme(Path(args.readme).read_text(), table, args.readme),
        ),
        (args.json, "--json", lambda: json_bytes(doc, args.json)),
    ):
        if path:
            out.write(path, text(), what)


def results_equal(a: dict, b: dict) -> bool:
    """Compare two benchmark documents, ignoring their "meta" blocks."""
    return a.get("results") == b.get("results")


def main(argv=None) -> int:
    """The command line; 0 on success, 2 on bad input (one line on stderr), 130 / 143 if
    interrupted by SIGINT / SIGTERM (workers stopped, no output written: the outputs are
    moved into place together at the end, :class:`~deploy_env.outputs.StagedOutputs`)."""
    ap = build_parser()
    args = ap.parse_args(argv)
    out = StagedOutputs(report=_report_written)
    with sigterm_as_interrupt():
        try:
            pl = plan(args)
            doc = run(pl)  # raises BenchmarkError only before any episode ran (Ray unreachable)
            with out:
                stage_outputs(doc, args, out)
                print(markdown_table(doc["results"]), flush=True)
        except (BenchmarkError, OutputPathError) as e:
            print(f"{ap.prog}: error: {e}", file=sys.stderr)
            return 2
        except OSError as e:  # an output that became unwritable during the run
            print(f"{ap.prog}: error: cannot write {e.filename}: {e.strerror}", file=sys.stderr)
            return 2
        except KeyboardInterrupt as e:
            if out.committed:  # arrived once every output was in place
                return interrupted(ap.prog, e, "after every output was written")
            return interrupted(ap.prog, e, "workers stopped, no output written")
    return 0


def _report_written(paths) -> None:
    for path in paths:
        print(f"wrote {path}", file=sys.stderr, flush=True)
