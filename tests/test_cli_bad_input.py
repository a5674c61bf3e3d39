"""The command lines on the agents' side (train.py, python -m agents.benchmark, the scripts):
a bad argument or a bad file is one line naming it on stderr, exit status 2, no traceback, and
nothing written.

``BAD_INPUT_CASES`` has the shape of tests/test_bad_input.py's ``CASES`` (what, call, exception
type, message regex), so that scripts/bad_input_table.py can list them: each call runs a command
line in-process and raises :class:`Refused` (a ``SystemExit`` whose text is the stderr line).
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
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"script_{name}", ROOT / "scripts" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    run_cli(mod.main, list(argv))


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
        r"error: argument --episodes: invalid int value: '2.5'",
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
        r"^scripts/tune.py: error: --trials must be >= 1, got 0",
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
        r"^scripts/tune.py: error: --out .*afile: is not a directory",
    ),
    (
        "scripts/wind_rule.py --episodes 0",
        lambda: script("wind_rule", "--episodes", "0", "--out", str(_scratch() / "w.json")),
        SystemExit,
        r"^scripts/wind_rule.py: error: --episodes must be in \[1, 1000\], got 0",
    ),
    (
        "scripts/wind_rule.py --out a directory",
        lambda: script("wind_rule", "--out", str(_scratch())),
        SystemExit,
        r"^scripts/wind_rule.py: error: --out .*: is a directory",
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
        r"^python -m agents.benchmark.headroom: error: --episodes must be an integer in \[1, 1000\]",
    ),
    (
        "headroom --plan-every 0",
        lambda: headroom("--plan-every", "0"),
        SystemExit,
        r"error: --plan-every must be an integer in \[1, 1000\]",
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
        r"error: output .*: is a directory",
    ),
]


@pytest.mark.parametrize(
    "what,call,exc,pattern", BAD_INPUT_CASES, ids=[c[0] for c in BAD_INPUT_CASES]
)
def test_bad_cli_input_is_one_line_and_exit_2(what, call, exc, pattern):
    with pytest.raises(exc) as err:
        call()
    assert err.value.code == 2, (what, err.value.code, str(err.value))
    text = str(err.value)
    assert "\n" not in text and "Traceback" not in text, (what, text)
    assert re.search(pattern, text), f"{what}: message {text!r} lacks {pattern!r}"
