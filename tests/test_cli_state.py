"""State left behind by the command lines: SIGTERM handled like SIGINT (workers stopped, no
orphan, nothing half-written), a failed --resume changes no file, an interrupted --overwrite
leaves no old result beside the new config, --help writes nothing."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from test_cli_bad_input import TINY_TRAIN, Refused, broken_run, train

from agents.training import callbacks

ROOT = Path(__file__).resolve().parents[1]


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    return env


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            state = f.read().rpartition(")")[2].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


def _descendants(pid: int) -> set[int]:
    parents: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    parents[int(entry)] = int(f.read().rpartition(")")[2].split()[1])
            except (FileNotFoundError, ProcessLookupError, IndexError, ValueError):
                pass
    out, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, p in parents.items() if p in frontier} - out
        out |= frontier
    return out


def _snapshot(root: Path) -> dict:
    return {
        str(p.relative_to(root)): (p.read_bytes(), p.stat().st_mtime_ns)
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_sigterm_stops_the_benchmark_workers_and_writes_nothing(tmp_path):
    out = tmp_path / "out.json"
    cmd = [sys.executable, "-m", "agents.benchmark", "--policies", "fixed:0,30,60,90", "oracle"]
    cmd += ["--scenarios", "random-v2", "--episodes", "400", "--validation-episodes", "400"]
    cmd += ["--executor", "process", "--workers", "2", "--shard-episodes", "121"]
    cmd += ["--json", str(out), "--markdown", str(tmp_path / "t.md"), "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=_env(), stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 120
        kids: set[int] = set()
        while time.time() < deadline and proc.poll() is None:
            kids = _descendants(proc.pid)
            if len(kids) >= 3:  # two workers and the resource tracker
                break
            time.sleep(0.2)
        assert proc.poll() is None and len(kids) >= 2, (kids, proc.poll())
        time.sleep(2.0)  # the workers are running units now
        kids |= _descendants(proc.pid)
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    err = proc.stderr.read()
    assert rc == 130, err
    assert "interrupted" in err and "Traceback" not in err, err
    deadline = time.time() + 20
    while time.time() < deadline and any(_alive(k) for k in kids):
        time.sleep(0.2)
    assert not [k for k in kids if _alive(k)], "orphaned processes"
    assert sorted(os.listdir(tmp_path)) == []  # no output, no temporary file


def test_failed_resume_changes_no_file():
    for how in ("state", "vecnormalize", "no_n_envs"):
        run = broken_run(how)
        before = _snapshot(run)
        with pytest.raises(Refused) as err:
            train("--resume", "--out", str(run), "--quiet")
        assert err.value.code == 2
        assert _snapshot(run) == before, how


def test_interrupted_overwrite_leaves_no_old_result_beside_the_new_config(tmp_path, monkeypatch):
    out = tmp_path / "run"
    train("--timesteps", "128", "--out", str(out), *TINY_TRAIN)
    assert (out / "results.json").is_file() and (out / "best").is_dir()
    old_started = json.loads((out / "config.json").read_text())["args"]["timesteps"]

    def crash(self, model):
        raise KeyboardInterrupt

    monkeypatch.setattr(callbacks.Run, "on_rollout_start", crash)
    with pytest.raises(Refused) as err:
        train("--overwrite", "--timesteps", "384", "--out", str(out), *TINY_TRAIN)
    assert err.value.code == 130
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["args"]["timesteps"] == 384 != old_started
    assert not (out / "results.json").exists() and not (out / "best").exists()
    assert not (out / "model.zip").exists()


@pytest.mark.slow
@pytest.mark.skipif(
    threading.current_thread() is not threading.main_thread(), reason="signals: main thread"
)
def test_sigterm_during_training_keeps_the_checkpoint_and_resumes(tmp_path, monkeypatch):
    out = tmp_path / "run"
    original = callbacks.Run.on_rollout_start

    def terminate(self, model):
        original(self, model)
        if model.num_timesteps >= 256:
            os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr(callbacks.Run, "on_rollout_start", terminate)
    argv = ["--timesteps", "512", "--checkpoint-freq", "128", "--out", str(out), *TINY_TRAIN]
    with pytest.raises(Refused) as err:
        train(*argv)
    assert err.value.code == 130 and "--resume" in str(err.value)
    latest = json.loads((out / "checkpoints" / "latest.json").read_text())
    assert latest["num_timesteps"] == 256
    assert not list(out.rglob(".tmp*")) and not list(out.rglob(".*.tmp"))
    monkeypatch.setattr(callbacks.Run, "on_rollout_start", original)
    train("--resume", "--out", str(out), "--quiet", "--no-final-eval")
    assert json.loads((out / "checkpoints" / "latest.json").read_text())["num_timesteps"] == 512


@pytest.mark.slow
@pytest.mark.parametrize(
    "cmd",
    [
        ["train.py"],
        ["-m", "agents.benchmark"],
        ["-m", "agents.scenarios"],
        ["-m", "agents.benchmark.headroom"],
        ["scripts/tune.py"],
        ["scripts/tune_rescore.py"],
        ["scripts/wind_rule.py"],
        ["scripts/bench_eval.py"],
    ],
)
def test_help_writes_nothing(tmp_path, cmd):
    cmd = [str(ROOT / c) if c.endswith(".py") else c for c in cmd]
    r = subprocess.run(
        [sys.executable, *cmd, "--help"], cwd=tmp_path, env=_env(), capture_output=True, text=True
    )
    assert r.returncode == 0 and "usage:" in r.stdout, r.stderr
    assert os.listdir(tmp_path) == []
