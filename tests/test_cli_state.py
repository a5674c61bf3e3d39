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
from test_cli_bad_input import TINY_TRAIN, Refused, broken_run, ppo_run, train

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


def _signal_when_busy(proc, sig, settle: float) -> tuple[int, str, set[int]]:
    """Once ``proc`` has two workers and a resource tracker (``settle`` s later: they are at
    work), send ``sig``; its exit status, its stderr and the descendants seen."""
    try:
        deadline = time.time() + 120
        kids: set[int] = set()
        while time.time() < deadline and proc.poll() is None and len(kids) < 3:
            kids = _descendants(proc.pid)
            time.sleep(0.2)
        assert proc.poll() is None and len(kids) >= 2, (kids, proc.poll())
        time.sleep(settle)
        kids |= _descendants(proc.pid)
        proc.send_signal(sig)
        # generous: on a fresh clone the workers compile (numba) on a loaded machine, and the
        # command answers the signal between its calls (measured: 15 s warm, 92 s cold)
        rc = proc.wait(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return rc, proc.stderr.read(), kids


def _survivors(pids: set[int]) -> list[int]:
    """The processes of ``pids`` still alive 20 s on (at most)."""
    deadline = time.time() + 20
    while time.time() < deadline and any(_alive(k) for k in pids):
        time.sleep(0.2)
    return [k for k in pids if _alive(k)]


def _snapshot(root: Path) -> dict:
    """Every entry below ``root``: its bytes (a link: its target's path) and its mtime."""
    out = {}
    for p in sorted(root.rglob("*")):
        st = os.lstat(p)
        data = os.readlink(p) if p.is_symlink() else p.read_bytes() if p.is_file() else None
        out[str(p.relative_to(root))] = (data, st.st_mtime_ns)
    return out


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_sigterm_stops_the_benchmark_workers_and_writes_nothing(tmp_path):
    out = tmp_path / "out.json"
    cmd = [sys.executable, "-m", "agents.benchmark", "--policies", "fixed:0,30,60,90", "oracle"]
    cmd += ["--scenarios", "random-v2", "--episodes", "400", "--validation-episodes", "400"]
    cmd += ["--executor", "process", "--workers", "2", "--shard-episodes", "121"]
    cmd += ["--json", str(out), "--markdown", str(tmp_path / "t.md"), "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=_env(), stderr=subprocess.PIPE, text=True)
    rc, err, kids = _signal_when_busy(proc, signal.SIGTERM, settle=2.0)
    assert rc == 143, err
    assert "interrupted" in err and "Traceback" not in err, err
    assert not _survivors(kids), "orphaned processes"
    assert sorted(os.listdir(tmp_path)) == []  # no output, no temporary file


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_stops_the_distill_workers(tmp_path, sig, code):
    """distill prepare with two worker processes, stopped mid-run: exit 143 / 130, one line, no
    traceback, no worker left (parent 1), nothing in the cache."""
    import shutil

    teachers = [tmp_path / "t0", tmp_path / "t1"]
    for t in teachers:
        shutil.copytree(ppo_run(), t)
    cache = tmp_path / "cache"
    cmd = [sys.executable, "-m", "agents.training.distill", "prepare", "--workers", "2"]
    cmd += ["--teachers", *map(str, teachers)]
    cmd += ["--cache", str(cache), "--n-plain", "4000", "--n-corner", "4000"]
    # started with the default SIGINT disposition, whatever this test process has (a Python
    # started with SIGINT ignored, as background jobs are, never raises KeyboardInterrupt)
    proc = subprocess.Popen(
        cmd,
        cwd=ROOT,
        env=_env(),
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    rc, err, kids = _signal_when_busy(proc, sig, settle=3.0)
    assert rc == code, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert not _survivors(kids), "orphaned workers"
    assert not cache.exists() or not list(cache.iterdir())


@pytest.mark.slow
@pytest.mark.parametrize(
    "how, extra, message",
    [
        ("state", (), r"state.pkl is corrupt"),
        ("vecnormalize", (), r"vecnormalize.pkl is corrupt"),
        ("no_n_envs", (), r"config.json is corrupt: it lacks args.n_envs"),
        ("config_value", (), r"config.json is corrupt: args.eval_episodes must be an integer"),
        ("progress", (), r"progress.csv is not a progress.csv \(not UTF-8"),
        ("progress_columns", (), r"progress.csv is not a progress.csv \(no time/total_timesteps"),
        ("no_vecnormalize", (), r"vecnormalize.pkl is missing: the run normalizes"),
        ("none", ("--timesteps", "32"), r"--timesteps 32 is below the 128 steps the run has done"),
        ("progress_link", (), r"progress.csv: is a symbolic link"),
    ],
)
def test_failed_resume_changes_no_file(how, extra, message):
    """A refused --resume: exit 2, one line naming the file, the run byte for byte (and mtime
    for mtime) as it was, a linked file's target too."""
    import re

    run = broken_run(how)
    before = _snapshot(run)
    target = run.parent / f"{run.name}_elsewhere.csv"
    target_before = target.read_bytes() if target.exists() else None
    with pytest.raises(Refused) as err:
        train("--resume", "--out", str(run), "--quiet", *extra)
    assert err.value.code == 2
    assert "\n" not in str(err.value) and re.search(message, str(err.value)), str(err.value)
    assert _snapshot(run) == before, how
    if target_before is not None:
        assert target.read_bytes() == target_before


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
    assert err.value.code == 143 and "--resume" in str(err.value)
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
        ["-m", "experiments.wind_rule"],
        ["scripts/bench_eval.py"],
        ["scripts/make_transmission_fixture.py"],
        ["-m", "agents.training.distill"],
        ["-m", "agents.benchmark.plots"],
        ["-m", "agents.benchmark.compare"],
        ["-m", "agents.benchmark.union"],
    ],
)
def test_help_writes_nothing(tmp_path, cmd):
    cmd = [str(ROOT / c) if c.endswith(".py") else c for c in cmd]
    r = subprocess.run(
        [sys.executable, *cmd, "--help"], cwd=tmp_path, env=_env(), capture_output=True, text=True
    )
    assert r.returncode == 0 and "usage:" in r.stdout, r.stderr
    assert os.listdir(tmp_path) == []
    git = ["git", "status", "--porcelain", "--untracked-files=no"]
    assert subprocess.run(git, cwd=ROOT, capture_output=True, text=True).stdout == _TRACKED


_TRACKED = subprocess.run(
    ["git", "status", "--porcelain", "--untracked-files=no"],
    cwd=ROOT,
    capture_output=True,
    text=True,
).stdout
