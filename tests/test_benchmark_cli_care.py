"""The benchmark's command lines (agents/benchmark): inputs never overwritten, outputs all or
nothing, every flag checked with its range, duplicates refused, signals clean, inputs regular
files, a sensible bootstrap."""

from __future__ import annotations

import json
import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_cli_bad_input import Refused, bench, compare, headroom, results_file, union

from agents.benchmark import cli as benchmark_cli
from agents.benchmark import plots
from deploy_env.outputs import StagedOutputs

ROOT = Path(__file__).resolve().parents[1]
TINY = ["--no-progress", "--executor", "serial", "--scenarios", "sidewind-sweep"]
TINY += ["--episodes", "2", "--validation-episodes", "2"]


def _refused(call, pattern: str) -> str:
    with pytest.raises(Refused) as err:
        call()
    text = str(err.value)
    assert err.value.code == 2, text
    assert "\n" not in text and "Traceback" not in text, text
    assert re.search(pattern, text), text
    return text


def _fake_run(root: Path) -> Path:
    """A directory shaped like a train.py run (config.json, model.zip, best/model.zip)."""
    run = root / "run"
    (run / "best").mkdir(parents=True)
    (run / "config.json").write_text(json.dumps({"args": {"algo": "ppo"}}))
    for f in ("model.zip", "best/model.zip", "best/vecnormalize.pkl"):
        (run / f).write_bytes(b"model bytes")
    return run


# 1 -------------------------------------------------------------- the run of RUN/best is an input
@pytest.mark.parametrize("spec", ["best", "best/model.zip"])
def test_an_output_inside_the_run_of_a_best_model_is_refused(tmp_path, spec):
    run = _fake_run(tmp_path)
    _refused(
        lambda: bench("--policies", f"ppo:{run / spec}", "--json", str(run / "model.zip")),
        r"error: --json .*run/model.zip: lies inside the input --policies ppo:.* \(its run "
        r"directory\) .*run; write elsewhere",
    )
    assert (run / "model.zip").read_bytes() == b"model bytes"
    assert sorted(p.name for p in run.iterdir()) == ["best", "config.json", "model.zip"]


# 2 ------------------------------------------------------------------ outputs all or nothing
def test_interrupted_while_drawing_the_figures_leaves_nothing(tmp_path, monkeypatch):
    def interrupt(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "plot_best_gamma", interrupt)  # the second figure
    out = tmp_path / "P"
    argv = ["--policies", "fixed:70", *TINY, "--json", str(out / "a.json")]
    argv += ["--plots", str(out / "plots"), "--markdown", str(out / "m.md")]
    assert benchmark_cli.main(argv) == 130
    assert os.listdir(tmp_path) == []  # no figure, no temporary file, no directory made


def test_a_failed_write_leaves_nothing_and_keeps_what_was_there(tmp_path, monkeypatch):
    (tmp_path / "m.md").write_text("the user's table\n")

    def fail(*a, **k):
        raise OSError(28, "No space left on device", "x")

    monkeypatch.setattr(benchmark_cli, "json_bytes", fail)  # the last output
    argv = ["--policies", "fixed:70", *TINY, "--json", str(tmp_path / "new" / "a.json")]
    argv += ["--markdown", str(tmp_path / "m.md"), "--plots", str(tmp_path / "plots")]
    assert benchmark_cli.main(argv) == 2
    assert sorted(os.listdir(tmp_path)) == ["m.md"]
    assert (tmp_path / "m.md").read_text() == "the user's table\n"


def test_an_interruption_while_the_outputs_are_moved_undoes_the_move(tmp_path, monkeypatch):
    old = tmp_path / "a.json"
    old.write_text("old\n")
    replace, reported = os.replace, []

    def interrupt_on_the_last_move(src, dst):  # signals held back: delivered after the undo
        replace(src, dst)
        if Path(dst).name == "b.md":
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(os, "replace", interrupt_on_the_last_move)
    out = StagedOutputs(report=reported.append)
    with pytest.raises(KeyboardInterrupt):
        with out:
            out.write(old, "new\n", "--json")
            out.write(tmp_path / "d" / "e" / "b.md", "new\n", "--markdown")
    assert not out.committed and reported == []  # nothing said to be written
    assert sorted(os.listdir(tmp_path)) == ["a.json"] and old.read_text() == "old\n"


def test_an_interruption_while_the_outputs_are_reported_leaves_them(tmp_path):
    old = tmp_path / "a.json"
    old.write_text("old\n")
    reported = []

    def interrupt_while_reporting(paths):  # after the commit point: delivered after the report
        os.kill(os.getpid(), signal.SIGINT)
        reported.extend(paths)

    out = StagedOutputs(report=interrupt_while_reporting)
    with pytest.raises(KeyboardInterrupt):
        with out:
            out.write(old, "new\n", "--json")
            out.write(tmp_path / "d" / "b.md", "new\n", "--markdown")
    assert out.committed and reported == [old, tmp_path / "d" / "b.md"]
    assert old.read_text() == "new\n" and (tmp_path / "d" / "b.md").read_text() == "new\n"
    assert sorted(os.listdir(tmp_path)) == ["a.json", "d"]  # no temporary file, no backup


# 3 ------------------------------------------------------------ --oracle-step checked always
@pytest.mark.parametrize("step", ["nan", "-1", "0", "121", "abc"])
def test_oracle_step_is_checked_without_an_oracle(step):
    _refused(
        lambda: bench("--policies", "fixed:70", "--oracle-step", step),
        r"error: argument --oracle-step: must be a finite number in \(0, 120\] deg, got",
    )


# 4 ------------------------------------------------------------------------- duplicates refused
@pytest.mark.parametrize(
    "policies", [["oracle", "oracle:1"], ["oracle:1.0", "oracle"], ["fixed:70", "fixed:70.0"]]
)
def test_one_policy_under_two_labels_is_refused(policies):
    _refused(lambda: bench("--policies", *policies), r"error: policy listed twice")


def test_the_same_oracle_under_another_step_default_is_refused():
    _refused(
        lambda: bench("--policies", "oracle:2", "oracle", "--oracle-step", "2"),
        r"error: policy listed twice: 'oracle:2' and 'oracle' are the same oracle policy",
    )


def test_headroom_variant_listed_twice_is_refused():
    _refused(
        lambda: headroom("--variants", "random,strong,random"),
        r"headroom: error: --variants: random listed twice; give each once",
    )


# 5 ---------------------------------------------------------- compare / union: clean signals
def _env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _signal_when_busy(cmd, sig, cwd, cpu: float = 3.5):
    """Run ``cmd``, send ``sig`` once it has used ``cpu`` seconds (past its imports)."""
    proc = subprocess.Popen(
        cmd, cwd=cwd, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    deadline = time.monotonic() + 120
    while proc.poll() is None and time.monotonic() < deadline:
        if _cpu_seconds(proc.pid) >= cpu:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "finished before it was signalled: give it more work"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    return proc.returncode, err


def _big_results(path: Path, scenarios: int, runs: int) -> Path:
    rnd = random.Random(0)

    def rec():
        return {"return": rnd.random(), "success": rnd.random() < 0.5, "failure": None}

    res = {
        "scenario_set": {"name": "s", "sha256": "abc"},
        "scenarios": [{"seed": i, "wind": [0.0, 1.0, 0.0]} for i in range(scenarios)],
        "episodes": {
            "a": [[rec() for _ in range(scenarios)] for _ in range(runs)],
            "b": [[rec() for _ in range(scenarios)]],
        },
    }
    path.write_text(json.dumps({"results": res}))
    return path


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.parametrize("tool", ["compare", "union"])
def test_compare_and_union_stop_cleanly_on_a_signal(tmp_path, tool, sig, code):
    if tool == "compare":  # minutes of bootstrap
        big = _big_results(tmp_path / "big.json", 4000, 4)
        args = [str(big), "a", "b", "--bootstrap-reps", "100000"]
    else:  # reading and checking many records
        big = _big_results(tmp_path / "big.json", 20000, 1)
        args = [str(big)] * 16
    cmd = [sys.executable, "-m", f"agents.benchmark.{tool}", *args]
    rc, err = _signal_when_busy(cmd, sig, tmp_path)
    assert rc == code, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert sorted(os.listdir(tmp_path)) == ["big.json"]


# 6 ------------------------------------------------------------ compare / union: regular files
@pytest.mark.parametrize("tool", ["compare", "union"])
def test_compare_and_union_refuse_a_fifo_and_a_device(tmp_path, tool):
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    call = compare if tool == "compare" else union
    tail = ["a", "b"] if tool == "compare" else []

    def too_long(signum, frame):  # before the fix the FIFO blocked the read for ever
        raise TimeoutError("the read blocked")

    previous = signal.signal(signal.SIGALRM, too_long)
    signal.alarm(30)
    try:
        for path, kind in ((fifo, "a FIFO"), ("/dev/zero", "a character device")):
            pattern = rf"error: .*: is {kind}; give a regular file"
            _refused(lambda p=path: call(str(p), *tail), pattern)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    _refused(lambda: call(str(tmp_path), *tail), r"error: .*: is a directory; give a regular")


# 7 ------------------------------------------------------- integers name the flag and the range
@pytest.mark.parametrize(
    "call, pattern",
    [
        (
            lambda: bench("--policies", "fixed:70", "--episodes", "2.5"),
            r"argument --episodes: must be an integer in \[1, N\], N the number of scenarios",
        ),
        (
            lambda: bench("--policies", "fixed:70", "--validation-episodes", "x"),
            r"argument --validation-episodes: must be an integer in \[1, N\]",
        ),
        (
            lambda: bench("--policies", "fixed:70", "--workers", "1.5"),
            r"argument --workers: must be an integer in \[1, inf\), got '1.5'",
        ),
        (
            lambda: bench("--policies", "fixed:70", "--slots", "0"),
            r"argument --slots: must be an integer in \[1, inf\), got '0'",
        ),
        (
            lambda: bench("--policies", "fixed:70", "--shard-episodes", "nan"),
            r"argument --shard-episodes: must be an integer in \[1, inf\), got 'nan'",
        ),
        (
            lambda: headroom("--episodes", "nan"),
            r"argument --episodes: --episodes must be an integer in \[1, 1000\], got 'nan'",
        ),
        (
            lambda: headroom("--plan-episodes", "2.5"),
            r"argument --plan-episodes: --plan-episodes must be an integer in \[0, 1000\]",
        ),
        (
            lambda: headroom("--validation-episodes", "0"),
            r"argument --validation-episodes: .* must be an integer in \[1, 1000\], got '0'",
        ),
        (
            lambda: headroom("--plan-every", "x"),
            r"argument --plan-every: --plan-every must be an integer in \[1, 1000\], got 'x'",
        ),
    ],
)
def test_integer_flags_name_the_flag_and_the_range(call, pattern):
    _refused(call, pattern)


def test_episodes_beyond_the_set_name_its_size():
    _refused(
        lambda: bench("--policies", "fixed:70", "--scenarios", "sidewind-sweep", "--episodes", "0"),
        r"error: --episodes must be in \[1, 41\] \(sidewind-sweep has 41 scenarios\), got 0",
    )


# 8 --------------------------------------------------------------- a sensible bootstrap
@pytest.mark.parametrize("reps", ["1", "99"])
def test_too_few_bootstrap_resamples_are_refused(reps):
    pattern = r"argument --bootstrap-reps: must be an integer in \[100, 100000\]"
    _refused(lambda: compare(results_file(), "a", "b", "--bootstrap-reps", reps), pattern)
    _refused(lambda: bench("--policies", "fixed:70", "--bootstrap-reps", reps), pattern)


def test_the_least_bootstrap_holds_its_point_estimate(capsys):
    from agents.benchmark.compare import main

    out = main([results_file(), "a", "b", "--bootstrap-reps", "100"])
    point, (lo, hi), _ = out["return"]
    assert lo <= point <= hi
