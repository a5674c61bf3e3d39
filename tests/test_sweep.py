"""The sweep command (agents.training.sweep): its plan, its refusals, and real tiny sweeps on
the local pool and on a local Ray (complete runs skipped, a killed sweep resumed, nothing
trained twice)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agents.training import sweep

ROOT = Path(__file__).resolve().parents[1]
TINY = (
    "--timesteps 256 --n-envs 2 --val-episodes 2 --eval-episodes 2 --checkpoint-freq 128 "
    "--eval-freq 128 --no-progress-bar --hyperparams n_steps:64 batch_size:128 n_epochs:1"
)


def _sweep(*args, check=True, timeout=600):
    p = subprocess.run(
        [sys.executable, "-m", "agents.training.sweep", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    if check and p.returncode != 0:
        raise AssertionError(f"exit {p.returncode}\n{p.stdout}\n{p.stderr}")
    return p


def _main(*args, capsys):
    """The sweep in this process: (exit status, stdout, stderr)."""
    try:
        code = sweep.main(list(args))
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


def _tree(path: Path) -> dict:
    """Every file under ``path`` with its bytes (the state a refused command must not touch)."""
    if not path.exists():
        return {}
    return {str(p.relative_to(path)): p.read_bytes() for p in path.rglob("*") if p.is_file()}


# ------------------------------------------------------------------------------ the plan
def test_seeds_algos_and_variants_are_parsed_and_checked():
    assert sweep.parse_seeds("0-3,7,2") == [0, 1, 2, 3, 7]
    assert sweep.parse_algos("PPO,a2c,ppo") == ["ppo", "a2c"]
    assert sweep.parse_variants("random,note") == ["random", "note"]
    for bad in ("3-1", "x", "", "-2"):
        with pytest.raises(Exception, match="seed"):
            sweep.parse_seeds(bad)
    with pytest.raises(Exception, match="'foo' is not one of"):
        sweep.parse_algos("ppo,foo")
    with pytest.raises(Exception, match="'windy' is not one of"):
        sweep.parse_variants("windy")


@pytest.mark.parametrize(
    "files, status",
    [
        ((), "new"),
        (("config.json",), "restart"),
        (("config.json", "checkpoints/latest.json"), "resume"),
        (("config.json", "checkpoints/latest.json", "results.json"), "complete"),
    ],
)
def test_the_status_of_a_run_comes_from_its_files(tmp_path, files, status):
    for f in files:
        (tmp_path / f).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / f).write_text("{}")
    assert sweep.run_status(tmp_path) == status
    run = sweep.Run("random", "ppo", 3, tmp_path, tmp_path / "log", status)
    argv = run.argv(["--timesteps", "64"])
    assert argv[:8] == [
        "--variant",
        "random",
        "--algo",
        "ppo",
        "--seed",
        "3",
        "--out",
        str(tmp_path),
    ]
    assert ("--resume" in argv) == (status == "resume")
    assert ("--overwrite" in argv) == (status == "restart")


def test_dry_run_lists_every_run_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "sw"
    code, stdout, _ = _main("--algos", "ppo,a2c", "--seeds", "0-2", "--variants", "random,note", "--out",
               str(out), "--train-args", "--timesteps 512", "--dry-run", capsys=capsys)  # fmt: skip
    assert code == 0 and not out.exists()
    lines = [x for x in stdout.splitlines() if x.startswith("  new")]
    assert len(lines) == 12
    assert all("--timesteps 512" in x and "-m agents.training" in x for x in lines)
    assert stdout.startswith(f"12 runs under {out}: 12 new")


@pytest.mark.parametrize(
    "args, message",
    [
        (("--train-args", "--seed 3"), "--train-args: --seed is set by the sweep for each run"),
        (("--train-args=--out=x",), "--train-args: --out is set by the sweep"),
        (("--train-args", "--timesteps -3"), "train.py refuses it: argument --timesteps"),
        (("--train-args=--bogus",), "train.py refuses it: unrecognized arguments: --bogus"),
        (("--train-args", "'unclosed"), "--train-args"),
        (("--workers", "0"), "--workers must be >= 1, got 0"),
        (("--cpus-per-run", "0"), "--cpus-per-run must be >= 1, got 0"),
        (("--seeds", "999999999-1000000000"), "--seeds: training seeds must lie in"),
        pytest.param(
            ("--ray", "10.255.255.1:1"),
            "--ray 10.255.255.1:1: cannot start or reach Ray",
            marks=pytest.mark.slow,
        ),
    ],
)
def test_bad_arguments_are_refused_in_one_line_and_change_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "sw"
    code, _, stderr = _main("--out", str(out), "--seeds", "0", *args, capsys=capsys)
    assert code == 2, stderr
    err = stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("python -m agents.training.sweep: error: ")
    assert message in err[0]
    assert not out.exists()


def test_a_directory_that_is_not_a_sweep_or_holds_another_sweep_is_refused(tmp_path, capsys):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("a user's file")
    before = _tree(foreign)
    code, _, err = _main("--out", str(foreign), "--seeds", "0", capsys=capsys)
    assert code == 2 and "holds files but no sweep.json" in err
    assert _tree(foreign) == before

    other = tmp_path / "other"
    other.mkdir()
    (other / "sweep.json").write_text(json.dumps({"train_args": ["--timesteps", "64"]}))
    before = _tree(other)
    code, _, err = _main("--out", str(other), "--seeds", "0", "--train-args", "--timesteps 128",
                         capsys=capsys)  # fmt: skip
    assert code == 2
    assert "were trained with --train-args '--timesteps 64', not '--timesteps 128'" in err
    assert _tree(other) == before


# ------------------------------------------------------------------------------ real sweeps
def history(r: dict) -> list:
    """A run's validation history without its timings."""
    return [{k: v for k, v in e.items() if k != "seconds"} for e in r["validation_history"]]


def _results(out: Path, name: str) -> dict:
    return json.loads((out / name / "results.json").read_text())


@pytest.mark.slow
def test_a_local_sweep_completes_and_a_second_one_trains_nothing(tmp_path):
    out = tmp_path / "sw"
    args = ("--algos", "ppo", "--seeds", "0-1", "--out", str(out), "--train-args", TINY)
    p = _sweep(*args, "--workers", "2")
    assert "all 2 runs complete" in p.stdout
    for k in (0, 1):
        r = _results(out, f"random/ppo/seed{k}")
        assert r["num_timesteps"] == 256 and r["table"]
        cfg = json.loads((out / f"random/ppo/seed{k}/config.json").read_text())
        assert cfg["args"]["seed"] == k and cfg["args"]["variant"] == "random"
        assert (out / "logs" / f"random-ppo-seed{k}.log").is_file()
    # the seeds differ, so the runs are not one run twice
    assert history(_results(out, "random/ppo/seed0")) != history(_results(out, "random/ppo/seed1"))
    before = _tree(out / "random")
    p = _sweep(*args)
    assert p.stdout.startswith(f"2 runs under {out}: 2 complete; 0 to run")
    assert _tree(out / "random") == before


@pytest.mark.slow
def test_a_killed_sweep_resumes_and_trains_nothing_twice(tmp_path):
    out = tmp_path / "sw"
    # long enough after its first checkpoint (128 steps) that a loaded machine cannot finish
    # the second run between the poll that sees the checkpoint and the kill
    train = TINY.replace("--timesteps 256", "--timesteps 4096").replace(
        "--eval-freq 128", "--eval-freq 1024"
    )
    args = ["--seeds", "0-1", "--workers", "1", "--out", str(out), "--train-args", train]
    proc = subprocess.Popen(
        [sys.executable, "-m", "agents.training.sweep", *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    first = out / "random/ppo/seed0"
    deadline = time.monotonic() + 300
    # kill it once the first run is complete and the second has a checkpoint
    while time.monotonic() < deadline and proc.poll() is None:
        if (first / "results.json").is_file() and sweep.run_status(
            out / "random/ppo/seed1"
        ) == "resume":
            break
        time.sleep(0.2)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=200)
    assert proc.returncode == 143, err
    assert "interrupted (SIGTERM)" in err
    second = out / "random/ppo/seed1"
    assert sweep.run_status(second) == "resume"
    assert not any(p.poll() is None for p in sweep.RUNNING)
    kept = (first / "results.json").read_bytes()
    done_steps = json.loads((second / "checkpoints/latest.json").read_text())["num_timesteps"]
    assert 0 < done_steps < 4096

    p = _sweep(*args)
    assert "1 complete, 1 resume; 1 to run" in p.stdout
    assert (first / "results.json").read_bytes() == kept  # not trained again
    cfg = json.loads((second / "config.json").read_text())
    assert len(cfg["resumed"]) == 1  # continued from its checkpoint, not started afresh
    log = (out / "logs/random-ppo-seed1.log").read_text()
    assert f"resuming {second}" in log
    assert _results(out, "random/ppo/seed1")["num_timesteps"] == 4096


@pytest.mark.slow
def test_a_sweep_on_a_local_ray_writes_the_same_run_directories(tmp_path):
    out = tmp_path / "sw"
    p = _sweep("--seeds", "0-1", "--ray", "local", "--workers", "2", "--out", str(out),
               "--train-args", TINY)  # fmt: skip
    assert "on a Ray (local)" in p.stdout and "all 2 runs complete" in p.stdout
    local = tmp_path / "local"
    _sweep("--seeds", "0", "--workers", "1", "--out", str(local), "--train-args", TINY)
    # the same run on Ray and on the local pool: the same validation history and table
    on_ray, here = _results(out, "random/ppo/seed0"), _results(local, "random/ppo/seed0")
    assert history(on_ray) == history(here)

    def numbers(r):
        return [(row["policy"], row["successes"], row["return"]) for row in r["table"]]

    assert numbers(on_ray) == numbers(here)
    assert os.path.isfile(out / "logs/random-ppo-seed1.log")


def test_a_second_sweep_into_a_running_one_is_refused(tmp_path, capsys):
    out = tmp_path / "sw"
    held = sweep.take_lock(out, "test")
    try:
        before = _tree(out)
        code, _, err = _main("--out", str(out), "--seeds", "0", capsys=capsys)
    finally:
        held.close()
    assert code == 2 and "another sweep is running there" in err
    assert _tree(out) == before and not (out / "sweep.json").exists()
