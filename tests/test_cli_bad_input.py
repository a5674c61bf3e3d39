"""The command lines on the agents' side (train.py, python -m agents.benchmark, the scripts):
a bad argument or a bad file is one line naming it on stderr, exit status 2, no traceback, and
nothing written.

``BAD_INPUT_CASES`` has the shape of tests/test_bad_input.py's ``CASES`` (what, call, exception
type, message regex), so that scripts/bad_input_table.py can list them (a section per command of
``BAD_INPUT_COMMANDS``): each call runs a command line in-process and raises :class:`Refused`
(a ``SystemExit`` whose text is the stderr line).
"""

from __future__ import annotations

import atexit
import contextlib
import functools
import io
import json
import os
import re
import shutil
import tempfile
from pathlib import Path

import pytest
from scripts_module import load_script

from agents.benchmark import cli as benchmark_cli
from agents.training import main as train_main

ROOT = Path(__file__).resolve().parents[1]
TINY_TRAIN = ["--n-envs", "2", "--no-final-eval", "--no-progress-bar", "--quiet"]
TINY_TRAIN += ["--val-episodes", "2", "--hyperparams", "n_steps:64", "batch_size:128"]
TINY_TRAIN += ["n_epochs:1"]


class Refused(SystemExit):
    """A command line's refusal: ``code`` its exit status, ``str()`` what it printed."""

    def __init__(self, code, message: str):
        super().__init__(code)
        self.message = message

    def __str__(self) -> str:
        return self.message


def _scratch() -> Path:
    """A fresh temporary directory, removed when the process exits."""
    d = Path(tempfile.mkdtemp(prefix="deploy-env-cli-"))
    atexit.register(shutil.rmtree, d, True)
    return d


def run_cli(main, argv) -> None:
    """Run ``main(argv)`` capturing stderr; raise :class:`Refused` unless it succeeded."""
    buf = io.StringIO()
    code = 0
    with contextlib.redirect_stderr(buf):
        try:
            rc = main(argv)
            code = rc if isinstance(rc, int) else 0
        except SystemExit as e:
            code = e.code if isinstance(e.code, int) else 1
    if code != 0:
        raise Refused(code, buf.getvalue().strip())


def train(*argv):
    run_cli(train_main, list(argv))


def bench(*argv):
    base = ["--no-progress", "--executor", "serial", "--validation-episodes", "2"]
    if "--json" not in argv:
        base += ["--json", str(_scratch() / "out.json")]
    if "--scenarios" not in argv:
        base += ["--scenarios", "sidewind-sweep", "--episodes", "2"]
    run_cli(benchmark_cli.main, [*argv, *base])


def headroom(*argv):
    from agents.benchmark import headroom as headroom_cli

    run_cli(headroom_cli.main, list(argv))


def script(name, *argv):
    """Run scripts/<name>.py's main (scripts/ is no package: loaded from its file)."""
    run_cli(load_script(name).main, list(argv))


def experiment(name, *argv):
    """Run experiments/<name>.py's main (``python -m experiments.<name>``)."""
    import importlib

    run_cli(importlib.import_module(f"experiments.{name}").main, list(argv))


@functools.lru_cache(maxsize=1)
def ppo_run() -> Path:
    """A tiny trained PPO run (built once per process)."""
    out = _scratch() / "ppo"
    train("--timesteps", "128", "--out", str(out), *TINY_TRAIN)
    return out


def broken_run(how: str) -> Path:
    """A copy of the tiny run with one file broken."""
    src = ppo_run()
    out = _scratch() / f"broken_{how}"
    shutil.copytree(src, out)
    ck = out / "checkpoints" / json.loads((out / "checkpoints" / "latest.json").read_text())["path"]
    if how == "no_n_envs":
        cfg = json.loads((out / "config.json").read_text())
        del cfg["args"]["n_envs"], cfg["hyperparameters"]["n_envs"]
        (out / "config.json").write_text(json.dumps(cfg))
    elif how == "state":
        (ck / "state.pkl").write_bytes(b"\x80\x04 this is not a pickle")
    elif how == "vecnormalize":
        (ck / "vecnormalize.pkl").write_bytes(b"")
    elif how == "no_vecnormalize":
        (ck / "vecnormalize.pkl").unlink()
    elif how == "config_value":
        cfg = json.loads((out / "config.json").read_text())
        cfg["args"]["eval_episodes"] = "abc"
        (out / "config.json").write_text(json.dumps(cfg))
    elif how == "progress":
        (out / "progress.csv").write_bytes(b"\xff\xfe\x00 garbage\n")
    elif how == "progress_columns":
        (out / "progress.csv").write_text("a,b\n1,2\n")
    elif how == "progress_link":
        target = out.parent / f"{out.name}_elsewhere.csv"
        target.write_text("keep me\n")
        (out / "progress.csv").unlink()
        os.symlink(target, out / "progress.csv")
    return out


def csv_file(text: str) -> str:
    p = _scratch() / "s.csv"
    p.write_text(text)
    return str(p)


def existing_file() -> str:
    p = _scratch() / "afile"
    p.write_text("keep me\n")
    return str(p)


def a_symlink() -> str:
    d = _scratch()
    (d / "target.json").write_text("{}\n")
    os.symlink(d / "target.json", d / "link.json")
    return str(d / "link.json")


def _run_with_symlinked_results() -> str:
    out = _scratch() / "run"
    out.mkdir()
    (out / "elsewhere.json").write_text("{}\n")
    os.symlink(out / "elsewhere.json", out / "results.json")
    return str(out)


def _json_file(data) -> Path:
    p = _scratch() / "s.json"
    p.write_text(json.dumps(data))
    return p


def compare(*argv):
    from agents.benchmark.compare import main

    run_cli(main, list(argv))


def union(*argv):
    from agents.benchmark.union import main

    run_cli(main, list(argv))


def plots(*argv):
    from agents.benchmark.plots import main

    run_cli(main, list(argv))


def distill(*argv):
    from agents.training.distill import main

    run_cli(main, list(argv))


def results_doc(**changes) -> dict:
    """A small benchmark ``--json`` (two policies, two scenarios) with ``changes`` applied:
    ``{"path.to.key": value}`` (dots and list indices; the value DELETE removes the key)."""
    rec = {"return": 1.0, "success": True, "failure": None, "gamma": 0.0, "I_B": 0.1, "I_C": 0.1}
    rec |= {"completion_time": 0.3, "transmission_impulse": 0.0, "peak_roll_deg": 1.0}
    res = {
        "scenario_set": {"name": "s", "sha256": "abc"},
        "scenarios": [{"seed": 1, "wind": [0.0, 1.0, 0.0]}, {"seed": 2, "wind": [0.0, 2.0, 0.0]}],
        "policies": [
            {"label": "a", "kind": "fixed", "gamma_deg": 0.0,
             "success_rate": {"value": 1.0, "ci": [0.3, 1.0]}},
            {"label": "b", "kind": "oracle", "success_rate": {"value": 1.0, "ci": [0.3, 1.0]}},
        ],
        "episodes": {"a": [[dict(rec), dict(rec)]], "b": [[dict(rec), dict(rec)]]},
    }  # fmt: skip
    doc = {"results": res}
    for path, value in changes.items():
        *head, last = path.split(".")
        node = doc
        for k in head:
            node = node[int(k)] if isinstance(node, list) else node[k]
        key = int(last) if isinstance(node, list) else last
        if value is DELETE:
            del node[key]
        else:
            node[key] = value
    return doc


DELETE = object()


def results_file(**changes) -> str:
    p = _scratch() / "bench.json"
    p.write_text(json.dumps(results_doc(**changes)))
    return str(p)


def deep_file() -> str:
    p = _scratch() / "deep.json"
    p.write_text("[" * 100_000 + "]" * 100_000)
    return str(p)


def fake_runs() -> tuple[Path, Path]:
    """Two directories that look like train.py runs (config.json, model.zip, vecnormalize.pkl):
    enough for the checks made before any work."""
    root = _scratch()
    for name in ("a", "b"):
        (root / name).mkdir()
        for f in ("config.json", "model.zip", "vecnormalize.pkl"):
            (root / name / f).write_text("{}\n")
    return root / "a", root / "b"


def yaml_file(body: str, name: str = "hp.yml", where: Path | None = None) -> str:
    p = (where or _scratch()) / name
    p.write_text(f"deploy_env/WingDeploy-v2:\n{body}")
    return str(p)


def linked_dir() -> Path:
    """A symbolic link to an empty directory."""
    d = _scratch()
    (d / "real").mkdir()
    os.symlink(d / "real", d / "link")
    return d / "link"


def scenario_file(n_copies: int = 1) -> str:
    s = [{"seed": 1, "wind": [0.0, 3.0, 0.0]}] * n_copies + [{"seed": 2, "wind": [0.0, 5.0, 0.0]}]
    return str(_json_file(s))


def trials_csv(text: str) -> str:
    d = _scratch()
    (d / "trials.csv").write_bytes(text.encode("latin-1"))
    return str(d)


def tiny_yaml_run_dir() -> tuple[str, str]:
    """An empty --out and a --conf-file inside it (named like one of the run's outputs)."""
    out = _scratch() / "run"
    out.mkdir()
    conf = yaml_file("  n_envs: 2\n  n_timesteps: 128\n  policy: MlpPolicy\n", "results.json", out)
    return str(out), conf


BAD_INPUT_COMMANDS = [
    "train.py",
    "benchmark",
    "scenario CSV",
    "scenario JSON",
    "compare",
    "union",
    "plots",
    "headroom",
    "distill prepare",
    "distill student",
    "scripts/tune.py",
    "scripts/tune_rescore.py",
    "experiments/wind_rule.py",
    "scripts/bench_eval.py",
    "scripts/make_transmission_fixture.py",
]
"""The commands of the rows (the prefixes of their ``what``): a section each in
docs/bad_input.md."""

BAD_INPUT_CASES = [
    # --- train.py
    (
        "train.py --hyperparams unknown key",
        lambda: train("--hyperparams", "n_stepz:64", *TINY_TRAIN[:-4]),
        SystemExit,
        r"^train.py: error: .*unknown key\(s\) \['n_stepz'\] for ppo",
    ),
    (
        "train.py --hyperparams a non-number",
        lambda: train("--out", str(_scratch() / "r"), "--hyperparams", "n_steps:abc"),
        SystemExit,
        r"^train.py: error: .*n_steps must be an integer in \[1, inf\).*'abc'",
    ),
    (
        "train.py --hyperparams 0",
        lambda: train("--out", str(_scratch() / "r"), "--hyperparams", "batch_size:0"),
        SystemExit,
        r"^train.py: error: .*batch_size must be an integer in \[1, inf\).*got 0",
    ),
    (
        "train.py --hyperparams a malformed value",
        lambda: train(
            "--out", str(_scratch() / "r"), "--hyperparams", "policy_kwargs:dict(net_arch=["
        ),
        SystemExit,
        r"^train.py: error: .*policy_kwargs: malformed value 'dict\(net_arch=\['",
    ),
    (
        "train.py --hyperparams a malformed schedule",
        lambda: train("--out", str(_scratch() / "r"), "--hyperparams", "learning_rate:lin_fast"),
        SystemExit,
        r"^train.py: error: .*learning_rate must be a number > 0 or 'lin_<number > 0>'",
    ),
    (
        "train.py --hyperparams a string where a number belongs",
        lambda: train("--out", str(_scratch() / "r"), "--hyperparams", "gamma:'0.99'"),
        SystemExit,
        r"^train.py: error: .*gamma must be a finite number in \(0, 1\].*'0.99'",
    ),
    (
        "train.py --hyperparams a string in env_kwargs",
        lambda: train(
            "--out", str(_scratch() / "r"), "--hyperparams", 'env_kwargs:{"deadline": "1"}'
        ),
        SystemExit,
        r"^train.py: error: .*env_kwargs deadline must be a finite number.*'1'",
    ),
    (
        "train.py --out an existing file",
        lambda: train("--out", existing_file()),
        SystemExit,
        r"^train.py: error: argument --out: --out .*afile: exists and is not a directory",
    ),
    (
        "train.py --resume on a config without n_envs",
        lambda: train("--resume", "--out", str(broken_run("no_n_envs")), "--quiet"),
        SystemExit,
        r"^train.py: error: --resume: .*config.json is corrupt: it lacks args.n_envs, "
        r"hyperparameters.n_envs",
    ),
    (
        "train.py --resume with a garbage state.pkl",
        lambda: train("--resume", "--out", str(broken_run("state")), "--quiet"),
        SystemExit,
        r"^train.py: error: --resume: checkpoint state .*state.pkl is corrupt",
    ),
    (
        "train.py --resume with an empty vecnormalize.pkl",
        lambda: train("--resume", "--out", str(broken_run("vecnormalize")), "--quiet"),
        SystemExit,
        r"^train.py: error: --resume: normalization file .*vecnormalize.pkl is corrupt",
    ),
    (
        "train.py --out whose results.json is a symbolic link",
        lambda: train("--out", _run_with_symlinked_results(), *TINY_TRAIN),
        SystemExit,
        r"^train.py: error: --out .*results.json: is a symbolic link; give a regular file path",
    ),
    # --- python -m agents.benchmark
    (
        "benchmark --env-kwargs a string where a number belongs",
        lambda: bench("--policies", "fixed:0", "--env-kwargs", '{"deadline": "1"}'),
        SystemExit,
        r"^python -m agents.benchmark: error: --env-kwargs deadline must be a finite number.*'1'",
    ),
    (
        "benchmark --env-kwargs a bool where a number belongs",
        lambda: bench("--policies", "fixed:0", "--env-kwargs", '{"launch_speed": true}'),
        SystemExit,
        r"error: --env-kwargs launch_speed must be a finite number.*True",
    ),
    (
        "benchmark --env-kwargs a string reward weight",
        lambda: bench("--policies", "fixed:0", "--env-kwargs", '{"reward_weights": {"time": "1"}}'),
        SystemExit,
        r"error: --env-kwargs reward_weights\['time'\] must be a finite number.*'1'",
    ),
    (
        "benchmark --env-kwargs an unknown argument",
        lambda: bench("--policies", "fixed:0", "--env-kwargs", '{"deadlines": 1}'),
        SystemExit,
        r"error: --env-kwargs: .*unexpected keyword argument 'deadlines'",
    ),
    (
        "benchmark --policies a2c:<a PPO run>",
        lambda: bench("--policies", f"a2c:{ppo_run()}"),
        SystemExit,
        r"error: policy 'a2c:.*': .* is a ppo run \(its config.json\), not a2c",
    ),
    (
        "benchmark --policies the same run twice",
        lambda: bench("--policies", f"ppo:{ppo_run()},{ppo_run()}/"),
        SystemExit,
        r"error: run directory given twice: .*ppo",
    ),
    (
        "benchmark --policies the same run under two specs",
        lambda: bench("--policies", f"ppo:{ppo_run()}", f"learned:{ppo_run()}"),
        SystemExit,
        r"error: run directory given twice",
    ),
    (
        "benchmark --json a symbolic link",
        lambda: bench("--policies", "fixed:0", "--json", a_symlink()),
        SystemExit,
        r"error: --json .*link.json: is a symbolic link; give a regular file path",
    ),
    (
        "benchmark --json a device node",
        lambda: bench("--policies", "fixed:0", "--json", "/dev/null"),
        SystemExit,
        r"error: --json /dev/null: is a character device",
    ),
    (
        "benchmark --markdown a directory",
        lambda: bench("--policies", "fixed:0", "--markdown", str(_scratch())),
        SystemExit,
        r"error: --markdown .*: is a directory",
    ),
    (
        "benchmark --validation sharing seeds with the test set",
        lambda: bench("--policies", "fixed:0", "--validation", "sidewind-sweep"),
        SystemExit,
        r"error: --validation sidewind-sweep shares 2 scenario seed\(s\) with --scenarios",
    ),
    (
        "benchmark --episodes not an integer",
        lambda: bench("--policies", "fixed:0", "--episodes", "2.5"),
        SystemExit,
        r"error: argument --episodes: must be an integer in \[1, N\], N the number of scenarios .*'2.5'",
    ),
    (
        "benchmark fixed gamma not a number",
        lambda: bench("--policies", "fixed:abc"),
        SystemExit,
        r"error: policy 'fixed:abc': gamma_deg must be a number in \[0, 180\] deg, got 'abc'",
    ),
    (
        "scenario CSV with a duplicated header column",
        lambda: bench(
            "--policies", "fixed:0", "--scenarios", csv_file("wind_east,wind_east\n1,2\n")
        ),
        SystemExit,
        r"error: --scenarios: .*s.csv: line 1: column\(s\) \['wind_east'\] given more than once",
    ),
    (
        "scenario CSV with a blank row",
        lambda: bench("--policies", "fixed:0", "--scenarios", csv_file("wind_east\n1\n\n2\n")),
        SystemExit,
        r"error: --scenarios: .*s.csv: line 3: blank row",
    ),
    (
        "scenario CSV with a row longer than its header",
        lambda: bench("--policies", "fixed:0", "--scenarios", csv_file("wind_east\n1,2\n")),
        SystemExit,
        r"error: --scenarios: .*s.csv: line 2: 2 cells, more than the header's 1",
    ),
    (
        "scenario CSV with a string in a numeric cell",
        lambda: bench("--policies", "fixed:0", "--scenarios", csv_file("wind_east\nstrong\n")),
        SystemExit,
        r"error: --scenarios: .*s.csv: line 2: column wind_east must be a number, got 'strong'",
    ),
    (
        "scenario JSON with a string where a number belongs",
        lambda: bench(
            "--policies",
            "fixed:0",
            "--scenarios",
            str(_json_file([{"seed": 1, "launch_speed": "30"}])),
        ),
        SystemExit,
        r"error: --scenarios: .*scenario 0: .*launch_speed.*'30'",
    ),
    (
        "scenario JSON with a bool seed",
        lambda: bench("--policies", "fixed:0", "--scenarios", str(_json_file([{"seed": True}]))),
        SystemExit,
        r"error: --scenarios: .*scenario 0: seed must be an integer in \[0, inf\).*True",
    ),
    # --- the scripts
    (
        "scripts/tune.py --trials 0",
        lambda: script("tune", "--trials", "0", "--out", str(_scratch() / "t")),
        SystemExit,
        r"^scripts/tune.py: error: argument --trials: --trials must be an integer in \[1, 100000\]",
    ),
    (
        "scripts/tune.py --val-episodes beyond train.py's range",
        lambda: script("tune", "--val-episodes", "20000", "--out", str(_scratch() / "t")),
        SystemExit,
        r"^scripts/tune.py: error: argument --val-episodes: .*\[1, 10000\], got '20000'",
    ),
    (
        "scripts/tune.py --reports more than --timesteps",
        lambda: script(
            "tune", "--reports", "300", "--timesteps", "256", "--out", str(_scratch() / "t")
        ),
        SystemExit,
        r"^scripts/tune.py: error: --reports must be <= --timesteps \(256\), got 300",
    ),
    (
        "scripts/tune.py --total-trials 0",
        lambda: script("tune", "--total-trials", "0", "--out", str(_scratch() / "t")),
        SystemExit,
        r"^scripts/tune.py: error: --total-trials must be >= 1, got 0",
    ),
    (
        "scripts/tune.py --out an existing file",
        lambda: script("tune", "--out", existing_file()),
        SystemExit,
        r"^scripts/tune.py: error: --out .*afile: exists and is not a directory",
    ),
    (
        "experiments/wind_rule.py --episodes 0",
        lambda: experiment("wind_rule", "--episodes", "0", "--out", str(_scratch() / "w.json")),
        SystemExit,
        r"^experiments/wind_rule.py: error: --episodes must be in \[1, 1000\], got 0",
    ),
    (
        "experiments/wind_rule.py --out a directory",
        lambda: experiment("wind_rule", "--out", str(_scratch())),
        SystemExit,
        r"^experiments/wind_rule.py: error: --out .*: is a directory",
    ),
    (
        "scripts/bench_eval.py --cores 0",
        lambda: script("bench_eval", "--cores", "0", "--json", str(_scratch() / "b.json")),
        SystemExit,
        r"^scripts/bench_eval.py: error: --cores must be >= 1, got 0",
    ),
    (
        "scripts/bench_eval.py --json a symbolic link",
        lambda: script("bench_eval", "--json", a_symlink()),
        SystemExit,
        r"^scripts/bench_eval.py: error: --json .*: is a symbolic link",
    ),
    # --- python -m agents.benchmark.headroom
    (
        "headroom --variants an unknown variant",
        lambda: headroom("--variants", "calm"),
        SystemExit,
        r"^python -m agents.benchmark.headroom: error: --variants: unknown variant 'calm'",
    ),
    (
        "headroom --episodes 0",
        lambda: headroom("--episodes", "0"),
        SystemExit,
        r"^python -m agents.benchmark.headroom: error: argument --episodes: --episodes must be an "
        r"integer in \[1, 1000\]",
    ),
    (
        "headroom --plan-every 0",
        lambda: headroom("--plan-every", "0"),
        SystemExit,
        r"error: argument --plan-every: --plan-every must be an integer in \[1, 1000\]",
    ),
    (
        "headroom --policies release: a missing file",
        lambda: headroom("--policies", "release:/nonexistent/seed0.json"),
        SystemExit,
        r"error: policy 'release:/nonexistent/seed0.json': run directory .* not found",
    ),
    (
        "headroom --json a directory",
        lambda: headroom("--json", str(_scratch())),
        SystemExit,
        r"error: --json .*: is a directory",
    ),
    # --- the examples of the one rule of outputs and inputs
    (
        "benchmark --json the --scenarios file",
        lambda: bench("--policies", "fixed:0", "--scenarios", (f := scenario_file()), "--json", f),
        SystemExit,
        r"error: --json .*s.json: is the input --scenarios .*s.json; an output must not replace",
    ),
    (
        "benchmark --markdown the same file as --json",
        lambda: bench("--policies", "fixed:0", "--json", (f := existing_file()), "--markdown", f),
        SystemExit,
        r"error: --markdown .*afile: is also the output --json .*afile; give two paths",
    ),
    (
        "benchmark --json in a symbolically linked directory",
        lambda: bench("--policies", "fixed:0", "--json", str(linked_dir() / "out.json")),
        SystemExit,
        r"error: --json .*link/out.json: its directory .*link is a symbolic link",
    ),
    (
        "benchmark --plots a symbolic link to a directory",
        lambda: bench("--policies", "fixed:0", "--plots", str(linked_dir())),
        SystemExit,
        r"error: --plots .*link: exists and is not a directory \(a symbolic link\)",
    ),
    (
        "benchmark --json inside a --policies run directory",
        lambda: bench("--policies", f"ppo:{ppo_run()}", "--json", str(ppo_run() / "b.json")),
        SystemExit,
        r"error: --json .*b.json: lies inside the input --policies ppo:",
    ),
    (
        "scenario JSON with the same scenario three times",
        lambda: bench("--policies", "fixed:0", "--scenarios", scenario_file(3)),
        SystemExit,
        r"error: --scenarios: .*s.json: scenario 1 repeats scenario 0 \(seed 1, the same wind",
    ),
    (
        "benchmark --bootstrap-reps absurd",
        lambda: bench("--policies", "fixed:0", "--bootstrap-reps", "10000000000"),
        SystemExit,
        r"error: argument --bootstrap-reps: must be an integer in \[100, 100000\], got '1e*0+'",
    ),
    (
        "compare: a return that is a string",
        lambda: compare(results_file(**{"results.episodes.a.0.1.return": "a"}), "a", "b"),
        SystemExit,
        r"compare: error: .*bench.json: not a benchmark --json: "
        r"results.episodes\['a'\]\[0\]\[1\].return must be a finite number, got 'a'",
    ),
    (
        "compare: a run that is null",
        lambda: compare(results_file(**{"results.episodes.b.0": None}), "a", "b"),
        SystemExit,
        r"results.episodes\['b'\]\[0\] must be a list of at least 1 item\(s\), got None",
    ),
    (
        "compare: no episodes",
        lambda: compare(results_file(**{"results.episodes": DELETE}), "a", "b"),
        SystemExit,
        r"compare: error: .*bench.json: not a benchmark --json: results lacks 'episodes'",
    ),
    (
        "compare: a success that is a number",
        lambda: compare(results_file(**{"results.episodes.a.0.0.success": 1}), "a", "b"),
        SystemExit,
        r"results.episodes\['a'\]\[0\]\[0\].success must be true or false, got 1",
    ),
    (
        "compare: a document nested 100000 deep",
        lambda: compare(deep_file(), "a", "b"),
        SystemExit,
        r"compare: error: .*deep.json: not a benchmark --json \(nested too deeply\)",
    ),
    (
        "compare --bootstrap-reps 0",
        lambda: compare(results_file(), "a", "b", "--bootstrap-reps", "0"),
        SystemExit,
        r"compare: error: argument --bootstrap-reps: must be an integer in \[100, 100000\]",
    ),
    (
        "union: a scenario set without its sha256",
        lambda: union(results_file(**{"results.scenario_set.sha256": DELETE})),
        SystemExit,
        r"union: error: .*bench.json: not a benchmark --json: results.scenario_set lacks 'sha256'",
    ),
    (
        "union: a wind of two numbers",
        lambda: union(results_file(**{"results.scenarios.1.wind": [0.0, 1.0]})),
        SystemExit,
        r"results.scenarios\[1\].wind must be a list of at least 3 item\(s\), got \[0.0, 1.0\]",
    ),
    (
        "union: a run shorter than the scenarios",
        lambda: union(results_file(**{"results.episodes.b.0": [{"return": 1.0, "success": True}]})),
        SystemExit,
        r"results.episodes\['b'\]\[0\] has 1 records for the 2 scenarios",
    ),
    (
        "union: a seed that is a string",
        lambda: union(results_file(**{"results.scenarios.0.seed": "1"})),
        SystemExit,
        r"results.scenarios\[0\].seed must be an integer in \[0, inf\).*'1'",
    ),
    (
        "plots: a success rate that is null",
        lambda: plots(results_file(**{"results.policies.1.success_rate": None}), str(_scratch())),
        SystemExit,
        r"plots: error: .*bench.json: not a benchmark --json: "
        r"results.policies\[1\].success_rate must be an object, got None",
    ),
    (
        "plots: a policy without its episodes",
        lambda: plots(results_file(**{"results.episodes.b": DELETE}), str(_scratch())),
        SystemExit,
        r"results.policies\[1\]: policy 'b' has no episodes\['b'\]",
    ),
    (
        "plots: a success without its completion time",
        lambda: plots(
            results_file(**{"results.episodes.a.0.0.completion_time": None}), str(_scratch())
        ),
        SystemExit,
        r"results.episodes\['a'\]\[0\]\[0\].completion_time must be a finite number, got None",
    ),
    (
        "plots: DIR the results file",
        lambda: plots((f := results_file()), f),
        SystemExit,
        r"plots: error: DIR .*bench.json: exists and is not a directory \(a file\)",
    ),
    (
        "plots: a figure's path the results file",
        lambda: plots(
            str(f := _json_file(results_doc()).rename(_scratch() / "best_gamma.png")),
            str(f.parent),
        ),
        SystemExit,
        r"plots: error: DIR .*best_gamma.png: is the input RESULTS.json .*best_gamma.png",
    ),
    (
        "headroom --json and --markdown one file",
        lambda: headroom("--json", (f := str(_scratch() / "h")), "--markdown", f),
        SystemExit,
        r"headroom: error: --markdown .*h: is also the output --json .*h; give two paths",
    ),
    (
        "distill student --out the --init",
        lambda: distill(
            "student",
            "--teachers",
            *(t := list(map(str, fake_runs()))),
            "--init",
            t[0],
            "--out",
            t[0],
            "--cache",
            str(_scratch()),
        ),  # fmt: skip
        SystemExit,
        r"distill: error: --out .*a: is the input --init .*a; an output must not replace",
    ),
    (
        "distill student --out an existing train.py run",
        lambda: distill(
            "student",
            "--teachers",
            (t := fake_runs())[0].as_posix(),
            "--init",
            t[0].as_posix(),
            "--out",
            t[1].as_posix(),
            "--cache",
            str(_scratch()),
        ),  # fmt: skip
        SystemExit,
        r"distill: error: --out .*b: already holds a run \(config.json\); its files are not",
    ),
    (
        "distill prepare --cache a symbolic link",
        lambda: distill(
            "prepare", "--teachers", fake_runs()[0].as_posix(), "--cache", str(linked_dir())
        ),
        SystemExit,
        r"distill: error: --cache .*link: exists and is not a directory \(a symbolic link\)",
    ),
    (
        "distill prepare --cache inside a teacher",
        lambda: distill(
            "prepare", "--teachers", (t := fake_runs()[0]).as_posix(), "--cache", str(t / "c")
        ),
        SystemExit,
        r"distill: error: --cache .*a/c: lies inside the input --teachers .*a; write elsewhere",
    ),
    (
        "train.py --resume with a config.json value of the wrong type",
        lambda: train("--resume", "--out", str(broken_run("config_value")), "--quiet"),
        SystemExit,
        r"^train.py: error: --resume: .*config.json is corrupt: args.eval_episodes must be an "
        r"integer in \[1, 100000\], got 'abc'",
    ),
    (
        "train.py --resume with a garbage progress.csv",
        lambda: train("--resume", "--out", str(broken_run("progress")), "--quiet"),
        SystemExit,
        r"^train.py: error: --resume: .*progress.csv is not a progress.csv \(not UTF-8 CSV",
    ),
    (
        "train.py --resume --timesteps below the run's steps",
        lambda: train("--resume", "--out", str(broken_run("none")), "--timesteps", "32"),
        SystemExit,
        r"^train.py: error: --resume: --timesteps 32 is below the 128 steps the run has done "
        r"\(.*state.pkl\)",
    ),
    (
        "train.py --resume from a checkpoint without its vecnormalize.pkl",
        lambda: train("--resume", "--out", str(broken_run("no_vecnormalize")), "--quiet"),
        SystemExit,
        r"^train.py: error: --resume: .*vecnormalize.pkl is missing: the run normalizes",
    ),
    (
        "train.py --resume with progress.csv a symbolic link",
        lambda: train("--resume", "--out", str(broken_run("progress_link")), "--quiet"),
        SystemExit,
        r"^train.py: error: --out progress.csv .*progress.csv: is a symbolic link",
    ),
    (
        "train.py --out another run's directory (a config.json, no checkpoint)",
        lambda: train("--out", str(fake_runs()[0]), *TINY_TRAIN),
        SystemExit,
        r"^train.py: error: --out .*a: already holds a run \(config.json\); its files are not "
        r"replaced: pass --resume to continue it, --overwrite",
    ),
    (
        "train.py --extra-gammas with a gamma twice",
        lambda: train("--out", str(_scratch() / "r"), "--extra-gammas", "30,70,70.0", *TINY_TRAIN),
        SystemExit,
        r"^train.py: error: argument --extra-gammas: --extra-gammas: gamma 70 is given twice",
    ),
    (
        "train.py --conf-file a directory",
        lambda: train("--out", str(_scratch() / "r"), "--conf-file", str(_scratch()), *TINY_TRAIN),
        SystemExit,
        r"^train.py: error: --conf-file: .*: is a directory; give a YAML file",
    ),
    (
        "distill prepare with an empty pool",
        lambda: distill(
            "prepare",
            "--teachers",
            str(fake_runs()[0]),
            "--cache",
            str(_scratch() / "c"),
            "--n-plain",
            "0",
            "--n-corner",
            "0",
        ),  # fmt: skip
        SystemExit,
        r"distill: error: --n-plain and --n-corner: the pool needs at least one deployment",
    ),
    (
        "distill prepare with a teacher twice",
        lambda: distill(
            "prepare",
            "--teachers",
            str(a := fake_runs()[0]),
            f"{a}/",
            "--cache",
            str(_scratch() / "c"),
        ),  # fmt: skip
        SystemExit,
        r"distill: error: --teachers: .*again \(the same directory\)",
    ),
    (
        "benchmark the same policy under two labels",
        lambda: bench("--policies", "oracle", "oracle:1"),
        SystemExit,
        r"error: policy listed twice: 'oracle' and 'oracle:1' are the same oracle policy",
    ),
    (
        "benchmark --oracle-step nan without an oracle",
        lambda: bench("--policies", "fixed:70", "--oracle-step", "nan"),
        SystemExit,
        r"error: argument --oracle-step: must be a finite number in \(0, 120\] deg, got 'nan'",
    ),
    (
        "headroom --variants with a variant twice",
        lambda: headroom("--variants", "random,random"),
        SystemExit,
        r"headroom: error: --variants: random listed twice; give each once",
    ),
    (
        "train.py --conf-file one of the run's outputs",
        lambda: train("--out", (r := tiny_yaml_run_dir())[0], "--conf-file", r[1], *TINY_TRAIN),
        SystemExit,
        r"^train.py: error: --out results.json .*results.json: is the input --conf-file",
    ),
    (
        "train.py --hyperparams n_envs:true",
        lambda: train("--out", str(_scratch() / "r"), "--hyperparams", "n_envs:true"),
        SystemExit,
        r"^train.py: error: .*n_envs must be an integer in \[1, inf\), got True",
    ),
    (
        "train.py --hyperparams n_envs:2.7",
        lambda: train("--out", str(_scratch() / "r"), "--hyperparams", "n_envs:2.7"),
        SystemExit,
        r"^train.py: error: .*n_envs must be an integer in \[1, inf\), got 2.7",
    ),
    (
        "train.py --hyperparams n_envs:[2]",
        lambda: train("--out", str(_scratch() / "r"), "--hyperparams", "n_envs:[2]"),
        SystemExit,
        r"^train.py: error: .*n_envs must be an integer in \[1, inf\), got \[2\]",
    ),
    (
        "train.py --hyperparams n_timesteps:.inf",
        lambda: train("--out", str(_scratch() / "r"), "--hyperparams", "n_timesteps:.inf"),
        SystemExit,
        r"^train.py: error: .*n_timesteps must be an integer in \[1, inf\), got inf",
    ),
    (
        "train.py --hyperparams n_steps:1 batch_size:1 (PPO)",
        lambda: train("--out", str(_scratch() / "r"), "--hyperparams", "n_steps:1", "batch_size:1"),
        SystemExit,
        r"^train.py: error: .*batch_size must be >= 2 for ppo \(its advantage is normalized",
    ),
    (
        "train.py --hyperparams n_steps:1 with one env (PPO)",
        lambda: train(
            "--out", str(_scratch() / "r"), "--n-envs", "1", "--hyperparams", "n_steps:1"
        ),
        SystemExit,
        r"^train.py: error: .*n_steps \* n_envs must be >= 2 for ppo.*got n_steps 1 \* n_envs 1",
    ),
    (
        "train.py --conf-file n_envs: [2]",
        lambda: train("--conf-file", yaml_file("  n_envs: [2]\n  n_timesteps: 9\n  policy: M\n")),
        SystemExit,
        r"^train.py: error: --conf-file: hyperparameter file .*hp.yml: n_envs must be an integer "
        r"in \[1, inf\), got \[2\]",
    ),
    (
        "train.py --conf-file n_timesteps: .inf",
        lambda: train("--conf-file", yaml_file("  n_envs: 2\n  n_timesteps: .inf\n  policy: M\n")),
        SystemExit,
        r"^train.py: error: --conf-file: .*hp.yml: n_timesteps must be a finite number.*got inf",
    ),
    (
        "train.py --conf-file n_envs: true",
        lambda: train("--conf-file", yaml_file("  n_envs: true\n  n_timesteps: 9\n  policy: M\n")),
        SystemExit,
        r"^train.py: error: --conf-file: .*hp.yml: n_envs must be an integer.*got True",
    ),
    (
        "scripts/tune.py --out a symbolic link",
        lambda: script("tune", "--out", str(linked_dir())),
        SystemExit,
        r"^scripts/tune.py: error: --out .*link: exists and is not a directory \(a symbolic",
    ),
    (
        "scripts/tune_rescore.py a trials.csv without its columns",
        lambda: script("tune_rescore", "--out", trials_csv("trial,value\n1,2\n")),
        SystemExit,
        r"^scripts/tune_rescore.py: error: .*trials.csv: not a tune.py trials.csv \(a column",
    ),
    (
        "scripts/tune_rescore.py a trials.csv not UTF-8",
        lambda: script("tune_rescore", "--out", trials_csv("state,trial\n\xff,1\n")),
        SystemExit,
        r"^scripts/tune_rescore.py: error: .*trials.csv: not a tune.py trials.csv \('utf-8'",
    ),
    (
        "experiments/wind_rule.py --out in a symbolically linked directory",
        lambda: experiment("wind_rule", "--out", str(linked_dir() / "w.json")),
        SystemExit,
        r"^experiments/wind_rule.py: error: --out .*w.json: its directory .*link is a symbolic link",
    ),
    (
        "scripts/make_transmission_fixture.py --out a directory",
        lambda: script("make_transmission_fixture", "--out", str(_scratch())),
        SystemExit,
        r"error: argument --out: output .*: is a directory; give a regular file path",
    ),
]


def _trains(call) -> bool:
    """Whether a row's call needs the trained run (a training of seconds: marked slow)."""
    return bool({"ppo_run", "broken_run"} & set(call.__code__.co_names))


@pytest.mark.parametrize(
    "what,call,exc,pattern",
    [pytest.param(*c, marks=[pytest.mark.slow] if _trains(c[1]) else []) for c in BAD_INPUT_CASES],
    ids=[c[0] for c in BAD_INPUT_CASES],
)
def test_bad_cli_input_is_one_line_and_exit_2(what, call, exc, pattern):
    with pytest.raises(exc) as err:
        call()
    assert err.value.code == 2, (what, err.value.code, str(err.value))
    text = str(err.value)
    assert "\n" not in text and "Traceback" not in text, (what, text)
    assert re.search(pattern, text), f"{what}: message {text!r} lacks {pattern!r}"
