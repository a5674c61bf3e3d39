"""The command lines on the deploy_env side: one-line errors (exit 2), --help writes nothing,
SIGTERM handled like SIGINT (nothing half-written, no worker left behind).

``BAD_INPUT_CASES`` rows go into docs/bad_input.md (``python scripts/bad_input_table.py``).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

# every test runs a command in a subprocess: make test-fast leaves them out
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "scripts"
FIGURES = ("-m", "deploy_env.figures")


class CommandError(Exception):
    """The one line a command printed on stderr when it refused its input (exit status 2)."""


def command(*argv, timeout: float = 300.0, cwd=None):
    """Run ``python *argv``; raise CommandError(its stderr line) if it exited 2 with one line
    and no traceback, AssertionError otherwise."""
    r = subprocess.run(
        [sys.executable, *map(str, argv)],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd or ROOT,
    )
    lines = r.stderr.strip().splitlines()
    if r.returncode == 2 and len(lines) == 1 and "Traceback" not in r.stderr:
        raise CommandError(lines[0])
    raise AssertionError(f"exit {r.returncode}; stderr {r.stderr!r}")


def _script(name, *args):
    return lambda: command(SCRIPTS / f"{name}.py", *args)


def _figures(*args):
    return lambda: command(*FIGURES, *args)


# (what, call, exception type, regex of the message)
BAD_INPUT_CASES = [
    (
        "figures --jobs 0",
        _figures("--jobs", "0"),
        CommandError,
        r"--jobs: must be an integer in \[1, 64\], got '0'",
    ),
    ("figures --jobs not a number", _figures("--jobs", "two"), CommandError, r"--jobs.*'two'"),
    (
        "figures --set unknown field",
        _figures("--set", "wingspan=1.4"),
        CommandError,
        r"--set 'wingspan=1.4': unknown AircraftParams field 'wingspan'",
    ),
    (
        "figures --set invalid value",
        _figures("--set", "tail_area=-1"),
        CommandError,
        r"--set: tail_area must be a finite number in \[0, 10\] m\^2, got -1.0",
    ),
    (
        "figures --set a string value",
        _figures("--set", "wing_mass=heavy"),
        CommandError,
        r"wing_mass.*'heavy'",
    ),
    (
        "figures --set without =",
        _figures("--set", "tail_area"),
        CommandError,
        r"--set expects name=value",
    ),
    (
        "figures --out an existing file",
        _figures("--out", "README.md"),
        CommandError,
        r"--out: .*README.md: exists and is not a directory",
    ),
    (
        "bench_env --seconds 0",
        _script("bench_env", "--seconds", "0"),
        CommandError,
        r"--seconds: must be a finite number in \(0, 3600\] s",
    ),
    (
        "bench_env --sizes 0",
        _script("bench_env", "--sizes", "0"),
        CommandError,
        r"--sizes: must be an integer in \[1, 4096\]",
    ),
    (
        "bench_env --out a directory",
        _script("bench_env", "--out", "docs"),
        CommandError,
        r"--out: output docs: is a directory",
    ),
    (
        "bench_env --out a device",
        _script("bench_env", "--out", "/dev/null"),
        CommandError,
        r"/dev/null: is a character device",
    ),
    (
        "bench_physics --threads 0",
        _script("bench_physics", "--threads", "0"),
        CommandError,
        r"--threads: must be an integer in \[1, 256\]",
    ),
    (
        "bench_physics --out a device",
        _script("bench_physics", "--out", "/dev/null"),
        CommandError,
        r"/dev/null: is a character device",
    ),
    (
        "bench_interleaved --pairs 1",
        _script("bench_interleaved", "--against", "HEAD", "--pairs", "1"),
        CommandError,
        r"--pairs: must be an integer in \[2, 1000\]",
    ),
    (
        "bench_interleaved --against nowhere",
        _script("bench_interleaved", "--against", "no/such/checkout"),
        CommandError,
        r"--against no/such/checkout: neither a directory nor a git revision",
    ),
    (
        "bench_interleaved --out a device",
        _script("bench_interleaved", "--against", "HEAD", "--out", "/dev/null"),
        CommandError,
        r"/dev/null: is a character device",
    ),
    (
        "soak --steps 0",
        _script("soak", "--steps", "0"),
        CommandError,
        r"--steps: must be an integer in \[1, inf\)",
    ),
    (
        "soak --num-envs 5000",
        _script("soak", "--num-envs", "5000"),
        CommandError,
        r"--num-envs: must be an integer in \[1, 4096\]",
    ),
    (
        "soak --seed -1",
        _script("soak", "--seed", "-1"),
        CommandError,
        r"--seed: must be an integer in \[0, inf\)",
    ),
    (
        "make_readme_picture unknown flag",
        _script("make_readme_picture", "--size", "2"),
        CommandError,
        r"unrecognized arguments: --size 2",
    ),
    (
        "make_readme_picture --out a directory",
        _script("make_readme_picture", "--out", "docs"),
        CommandError,
        r"output docs: is a directory",
    ),
    (
        "bad_input_table --out a device",
        _script("bad_input_table", "--out", "/dev/null"),
        CommandError,
        r"/dev/null: is a character device",
    ),
]


@pytest.mark.parametrize(
    "what,call,exc,pattern", BAD_INPUT_CASES, ids=[c[0] for c in BAD_INPUT_CASES]
)
def test_bad_argument_is_one_line_exit_2(what, call, exc, pattern):
    with pytest.raises(exc) as err:
        call()
    assert re.search(pattern, str(err.value)), f"{what}: {str(err.value)!r} lacks {pattern!r}"


@pytest.mark.parametrize(
    "argv",
    [
        (*FIGURES, "--help"),
        (SCRIPTS / "bench_env.py", "--help"),
        (SCRIPTS / "bench_physics.py", "--help"),
        (SCRIPTS / "bench_interleaved.py", "--help"),
        (SCRIPTS / "soak.py", "--help"),
        (SCRIPTS / "make_readme_picture.py", "--help"),
        (SCRIPTS / "bad_input_table.py", "--help"),
    ],
    ids=lambda a: " ".join(map(str, a[-2:])),
)
def test_help_writes_nothing(argv, tmp_path):
    before = subprocess.run(
        ["git", "status", "--porcelain"], cwd=ROOT, capture_output=True, text=True
    )
    r = subprocess.run(
        [sys.executable, *map(str, argv)], capture_output=True, text=True, cwd=tmp_path
    )
    assert r.returncode == 0 and "usage:" in r.stdout
    after = subprocess.run(
        ["git", "status", "--porcelain"], cwd=ROOT, capture_output=True, text=True
    )
    assert before.stdout == after.stdout and not list(tmp_path.iterdir())


def _children(pid: int) -> set[int]:
    """The child processes of every thread of `pid`; a thread (or the process) that exits
    while it is read counts as having none."""
    out = set()
    try:
        tasks = list(Path(f"/proc/{pid}/task").iterdir())
    except FileNotFoundError:
        return out
    for task in tasks:
        try:
            text = (task / "children").read_text().split()
        except (FileNotFoundError, ProcessLookupError):
            continue
        out |= {int(c) for c in text}
    return out


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    stat = Path(f"/proc/{pid}/stat")
    return stat.exists() and stat.read_text().split(") ")[1][0] != "Z"


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_leaves_no_half_file_and_no_worker(sig, tmp_path):
    """figures with 2 worker processes, stopped mid-run: exit 143 / 130, one line, the
    workers gone, no temporary file and no half-written output."""
    out = tmp_path / "figs"
    p = subprocess.Popen(
        [sys.executable, *FIGURES, "--quick", "--jobs", "2", "--out", str(out)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    workers: set[int] = set()
    t0 = time.time()
    while time.time() - t0 < 120 and len(workers) < 2 and p.poll() is None:
        time.sleep(0.2)
        workers = _children(p.pid)
    assert len(workers) >= 2, "the worker processes did not start"
    time.sleep(1.0)
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == (143 if sig == signal.SIGTERM else 130), err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    time.sleep(0.5)
    assert not [w for w in workers if _alive(w)], "worker processes left behind"
    leftovers = [f.name for f in out.rglob("*") if ".tmp" in f.name] if out.exists() else []
    assert not leftovers
    assert not (out / "key_numbers.json").exists()


def _catches(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler installed for ``sig`` (its SigCgt mask)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False
    caught = next(line for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(int(caught.split()[1], 16) >> (sig - 1) & 1)


def test_sigterm_soak_writes_nothing(tmp_path):
    """soak.py stopped by SIGTERM mid-run: exit 143, one line, nothing written.  The signal
    is sent once the command's handler is in place (its imports can take longer than any
    fixed wait on a loaded machine with a cold numba cache), and a moment into the run."""
    target = tmp_path / "soak.json"
    p = subprocess.Popen(
        [
            sys.executable,
            SCRIPTS / "soak.py",
            "--steps",
            "100000000",
            "--num-envs",
            "4",
            "--out",
            str(target),
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    t0 = time.time()
    while time.time() - t0 < 300 and p.poll() is None and not _catches(p.pid, signal.SIGTERM):
        time.sleep(0.1)
    assert p.poll() is None, "soak.py ended before it could be stopped"
    time.sleep(3.0)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143, err
    assert "terminated" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
