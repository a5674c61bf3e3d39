"""The training command lines' care with their input and their state (agents.training: train.py,
the sweep, the distillation): abbreviated flags in the sweep's --train-args, a seed range
checked before it is expanded, the distillation's pool and teachers, duplicate gammas, the
timesteps trained, a --conf-file directory, and what an interruption leaves (before and after
the first checkpoint, and during train.py's imports)."""

from __future__ import annotations

import argparse
import builtins
import contextlib
import importlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_cli_bad_input import TINY_TRAIN, Refused, distill, fake_runs, train

from agents.training import callbacks, sweep

ROOT = Path(__file__).resolve().parents[1]
SWEEP = "python -m agents.training.sweep: error: "


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    return env


def _sweep(*argv) -> tuple[int, str]:
    """The sweep in this process: (exit status, stderr)."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = sweep.main(list(argv))
        except SystemExit as e:
            code = e.code
    return code, err.getvalue()


# ------------------------------------------------------------------------------ 1. --train-args
@pytest.mark.parametrize(
    "train_args, words",
    [
        (["--train-args", "--see 5"], "--see (train.py's --seed) is set by the sweep"),
        (["--train-args", "--ou /x"], "--ou (train.py's --out) is set by the sweep"),
        (["--train-args", "--varia note"], "--varia (train.py's --variant) is set by the sweep"),
        (["--train-args=--overw"], "--overw (train.py's --overwrite) is set by the sweep"),
        (["--train-args=--see=5"], "--see (train.py's --seed) is set by the sweep"),
        (["--train-args=--res"], "--res (train.py's --resume) is set by the sweep"),
        (["--train-args", "--o x"], "--o is ambiguous for train.py (it could be --out, --overwr"),
        (["--train-args", "--timesteps 256 --seed=3"], "--seed is set by the sweep"),
        (["--train-args=--he"], "--he is not a training argument"),
    ],
)
def test_the_sweep_refuses_abbreviations_of_its_own_flags(tmp_path, train_args, words):
    out = tmp_path / "sw"
    code, err = _sweep("--seeds", "0-1", "--out", str(out), "--dry-run", *train_args)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(SWEEP + "--train-args: "), err
    assert words in err, err
    assert not out.exists()


def test_the_sweep_still_takes_abbreviations_of_other_flags(tmp_path, capsys):
    code = sweep.main(["--seeds", "0", "--out", str(tmp_path / "s"), "--dry-run",
                       "--train-args", "--timest 256 --val-ep 2"])  # fmt: skip
    assert code == 0
    assert "--timest 256 --val-ep 2" in capsys.readouterr().out


# ------------------------------------------------------------------------------ 3. --seeds
def test_a_huge_seed_range_is_refused_before_it_is_expanded(tmp_path, monkeypatch):
    def small_range(*a):  # the sweep's own ranges stay within its seed limit
        r = builtins.range(*a)
        assert len(r) <= sweep.MAX_SEEDS + 1, f"range of {len(r)} seeds expanded"
        return r

    monkeypatch.setattr(sweep, "range", small_range, raising=False)
    t0 = time.perf_counter()
    code, err = _sweep("--seeds", "0-3000000000", "--out", str(tmp_path / "s"), "--dry-run")
    assert code == 2 and time.perf_counter() - t0 < 5
    assert "argument --seeds: give 1 to 1000 non-negative seeds, got '0-3000000000'" in err
    code, err = _sweep("--seeds", "0-999,1000-1999", "--out", str(tmp_path / "s"), "--dry-run")
    assert code == 2 and "give 1 to 1000" in err
    assert sweep.parse_seeds("0-999") == list(range(1000))


# ------------------------------------------------------------------------------ 4. distill
def _refused(call) -> str:
    with pytest.raises(Refused) as e:
        call()
    assert e.value.code == 2
    text = str(e.value)
    assert "\n" not in text and "Traceback" not in text, text
    return text


def test_distill_refuses_an_empty_pool_naming_the_flags(tmp_path):
    a, _ = fake_runs()
    cache = str(tmp_path / "DC")
    text = _refused(
        lambda: distill(
            "prepare", "--teachers", str(a), "--cache", cache, "--n-plain", "0", "--n-corner", "0"
        )  # fmt: skip
    )
    assert "--n-plain and --n-corner" in text and "at least one" in text, text
    assert "reshape" not in text
    text = _refused(lambda: distill("prepare", "--teachers", str(a), "--cache", cache,
                                    "--n-plain", "-1"))  # fmt: skip
    assert "argument --n-plain: must be an integer in [0, " in text and "n_plain" not in text
    text = _refused(lambda: distill("prepare", "--teachers", str(a), "--cache", cache,
                                    "--epochs", "0"))  # fmt: skip
    assert "argument --epochs: must be an integer in [1, 10000]" in text
    assert not (tmp_path / "DC").exists()


def test_distill_refuses_a_teacher_given_twice(tmp_path):
    a, _ = fake_runs()
    cache = str(tmp_path / "DC")
    for twice in ([str(a), str(a)], [str(a), f"{a}/"], [str(a), str(a.parent / "*")]):
        text = _refused(lambda t=twice: distill("prepare", "--teachers", *t, "--cache", cache))
        assert "--teachers: " in text and "again (the same directory)" in text, text
    assert not (tmp_path / "DC").exists()


def test_distill_init_is_compared_with_the_teachers_as_directories(tmp_path, monkeypatch):
    a, b = fake_runs()
    monkeypatch.chdir(a.parent)
    cache = str(tmp_path / "DC")

    def student(init: str, out: str) -> str:
        argv = ["student", "--teachers", "a", "--init", init, "--out", out, "--cache", cache]
        return _refused(lambda: distill(*argv))

    # ./a is the teacher a: the check that follows (the student's --out holds a run) is reached
    text = student("./a", str(b))
    assert "not one of the teachers" not in text and "must be one of" not in text, text
    assert "already holds a run" in text, text
    text = student("./b", "c")
    assert "--init must be one of the teachers ['a'], got './b'" in text


# ------------------------------------------------------------------------------ 5, 7: train.py
def test_duplicate_extra_gammas_are_refused(tmp_path):
    out = tmp_path / "r"
    tiny = ["--out", str(out), "--timesteps", "128", *TINY_TRAIN]  # tiny if it were accepted
    text = _refused(lambda: train("--extra-gammas", "70,70,70.0", *tiny))
    assert text.startswith("train.py: error: argument --extra-gammas: ")
    assert "gamma 70 is given twice" in text, text
    text = _refused(lambda: train("--extra-gammas", "30,70,70.0", *tiny))
    assert "gamma 70 is given twice ('70' and '70.0'" in text, text
    assert not out.exists()


def test_a_conf_file_directory_is_called_one(tmp_path):
    conf = ["--conf-file", str(tmp_path), "--out", str(tmp_path / "r"), "--timesteps", "128"]
    text = _refused(lambda: train(*conf, *TINY_TRAIN))
    assert text.startswith("train.py: error: --conf-file: ")
    assert "is a directory; give a YAML file" in text and "not found" not in text, text


# ------------------------------------------------------------------------------ 6. timesteps
def test_timesteps_are_rounded_up_to_whole_rollouts_and_recorded(tmp_path, capsys):
    from agents.training import main as train_main

    out = tmp_path / "r"
    res = train_main(["--timesteps", "1", "--out", str(out), *TINY_TRAIN])  # 64 x 2 envs
    assert res["num_timesteps"] == 128
    text = capsys.readouterr().out
    assert "--timesteps 1 rounded up to 128" in text and "n_steps 64 x n_envs 2" in text, text
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["args"]["timesteps"] == 128 == cfg["hyperparameters"]["n_timesteps"]
    assert json.loads((out / "checkpoints" / "latest.json").read_text())["num_timesteps"] == 128
    help_text = subprocess.run(
        [sys.executable, "train.py", "--help"], cwd=ROOT, env=_env(), capture_output=True,
        text=True, check=True,
    ).stdout  # fmt: skip
    assert "rounded up to whole rollouts" in " ".join(help_text.split())


# ------------------------------------------------------------------------------ 2. interruptions
def test_interrupted_before_the_first_checkpoint_resume_starts_it_again(tmp_path, monkeypatch):
    out = tmp_path / "r"

    def crash(self, model):
        raise KeyboardInterrupt

    original = callbacks.Run.on_rollout_start
    monkeypatch.setattr(callbacks.Run, "on_rollout_start", crash)
    with pytest.raises(Refused) as err:
        train("--timesteps", "256", "--out", str(out), *TINY_TRAIN)
    assert err.value.code == 130
    text = str(err.value)
    assert "before the first checkpoint" in text and "--resume" in text, text
    assert "the last checkpoint" not in text, text
    assert (out / "config.json").is_file() and not (out / "checkpoints" / "latest.json").exists()
    monkeypatch.setattr(callbacks.Run, "on_rollout_start", original)
    train("--resume", "--out", str(out), "--quiet", "--no-final-eval")  # what it says works
    assert json.loads((out / "checkpoints" / "latest.json").read_text())["num_timesteps"] == 256
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["args"]["timesteps"] == 256 and len(cfg["resumed"]) == 1


def test_resume_never_restarts_over_a_trained_model(tmp_path, monkeypatch):
    """A run without a checkpoint that holds a trained model (a validation saved best/ first,
    or its checkpoints were deleted) is not restarted by --resume: that would delete the model.
    The interruption's message names what is kept and --overwrite."""
    out = tmp_path / "r"

    def crash(self, model):
        raise KeyboardInterrupt

    monkeypatch.setattr(callbacks.Run, "on_rollout_start", crash)
    with pytest.raises(Refused):
        train("--timesteps", "256", "--out", str(out), *TINY_TRAIN)
    (out / "best").mkdir()  # as a validation before the first checkpoint leaves it
    (out / "best" / "model.zip").write_bytes(b"trained")
    monkeypatch.undo()
    with pytest.raises(Refused) as err:
        train("--resume", "--out", str(out), "--quiet", "--no-final-eval")
    assert err.value.code == 2, str(err.value)
    assert (out / "best" / "model.zip").read_bytes() == b"trained"
    run_module = importlib.import_module("agents.training.run")
    assert not run_module.restartable(out)
    cli_module = importlib.import_module("agents.training.cli")
    text = cli_module.interrupted_state(argparse.Namespace(out=out, overwrite=False))
    assert "best kept" in text and "--overwrite" in text, text


def test_interrupted_after_a_checkpoint_keeps_it(tmp_path, monkeypatch):
    out = tmp_path / "r"
    original = callbacks.Run.on_rollout_start

    def crash(self, model):
        original(self, model)
        if model.num_timesteps >= 256:
            raise KeyboardInterrupt

    monkeypatch.setattr(callbacks.Run, "on_rollout_start", crash)
    with pytest.raises(Refused) as err:
        train("--timesteps", "512", "--checkpoint-freq", "128", "--out", str(out), *TINY_TRAIN)
    assert err.value.code == 130
    assert f"the last checkpoint in {out / 'checkpoints'} is kept" in str(err.value)
    monkeypatch.setattr(callbacks.Run, "on_rollout_start", original)
    train("--resume", "--out", str(out), "--quiet", "--no-final-eval")
    assert json.loads((out / "checkpoints" / "latest.json").read_text())["num_timesteps"] == 512


def _wait_for(path: Path, proc, timeout=120.0) -> None:
    deadline = time.time() + timeout
    while not path.exists():
        assert proc.poll() is None and time.time() < deadline, "train.py ended or hung"
        time.sleep(0.01)


SIGNALLED = ["--timesteps", "100000", "--n-envs", "2", "--val-episodes", "2",
             "--eval-episodes", "2", "--no-progress-bar", "--quiet"]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("when", ["config.json", "checkpoints/latest.json"])
def test_a_real_sigint_leaves_what_its_message_says(tmp_path, when):
    """SIGINT once config.json exists (before the first checkpoint, most likely) and once the
    first checkpoint exists: the message matches the files, and its command continues."""
    out = tmp_path / "tint"
    cmd = [sys.executable, str(ROOT / "train.py"), "--out", str(out), *SIGNALLED]
    cmd += ["--checkpoint-freq", "100000" if when == "config.json" else "256"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=_env(), stderr=subprocess.PIPE, text=True)
    _wait_for(out / when, proc)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "train.py: interrupted (SIGINT); " in err, err
    latest = out / "checkpoints" / "latest.json"
    if latest.is_file():
        assert "is kept: continue with" in err, err
        steps = json.loads(latest.read_text())["num_timesteps"]
    else:
        assert "before the first checkpoint" in err and "--resume" in err, err
        assert (out / "config.json").is_file()
        steps = 256
    again = [sys.executable, str(ROOT / "train.py"), "--out", str(out), "--resume"]
    again += ["--timesteps", str(steps), "--no-final-eval", "--quiet", "--no-progress-bar"]
    subprocess.run(again, cwd=tmp_path, env=_env(), check=True, capture_output=True)
    assert json.loads(latest.read_text())["num_timesteps"] == steps


# ------------------------------------------------------------------------------ 8. imports
@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.parametrize(
    "prog, command",
    [
        ("train.py", [str(ROOT / "train.py"), "--out", "r", *SIGNALLED]),
        ("python -m agents.training", ["-m", "agents.training", "--out", "r", *SIGNALLED]),
        (
            "python -m agents.benchmark",
            ["-m", "agents.benchmark", "--policies", "fixed:70", "--json", "r/a.json"],
        ),
    ],
)
def test_a_signal_during_the_imports_exits_cleanly(tmp_path, sig, code, prog, command):
    proc = subprocess.Popen(
        [sys.executable, *command], cwd=tmp_path, env=_env(), stderr=subprocess.PIPE, text=True
    )
    time.sleep(0.4)  # the imports (numba's kernels, torch) take a second or two
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert f"{prog}: interrupted" in err, err
    assert not (tmp_path / "r").exists()
