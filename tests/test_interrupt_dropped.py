"""An interruption that a callback from C drops still stops the command (deploy_env.files).

Python runs a signal's handler in the main thread wherever it is; inside a Python function
called from C through ctypes (numba's compiler calls its object cache so), the handler's
exception is printed and dropped, and the caller goes on.  A command must not then write its
outputs and exit 0 as if never interrupted.
"""

from __future__ import annotations

import ctypes
import os
import signal
import time

import pytest

from deploy_env import cli, files

CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int)


def _signal_inside_callback(signum: int) -> None:
    """Send ``signum`` to this process from inside a ctypes callback, where the handler's
    exception is dropped (ctypes prints "Exception ignored on calling ctypes callback")."""

    def body():
        os.kill(os.getpid(), signum)
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:  # the handler runs between these bytecodes
            pass
        return 0

    CALLBACK(body)()  # returns (ctypes' value for a failed callback): the exception is dropped


pytestmark = pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")


@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_dropped_interruption_writes_nothing_and_exits_as_interrupted(tmp_path, signum, status):
    out = tmp_path / "out.txt"
    reached = []

    def main(argv):
        _signal_inside_callback(signum)
        reached.append("after the callback")  # the command goes on, as with numba
        files.atomic_write(out, "result")
        reached.append("after the write")
        return 0

    assert cli.run(main, [], prog="cmd") == status
    assert reached == ["after the callback"]  # the write raised the interruption again
    assert not out.exists() and list(tmp_path.iterdir()) == []  # no temporary file either


def test_a_dropped_interruption_is_not_a_success_without_a_write():
    def main(argv):
        _signal_inside_callback(signal.SIGINT)
        return 0

    assert cli.run(main, [], prog="cmd") == 130


def test_a_reported_interruption_does_not_stop_later_writes(tmp_path):
    """A command that reports its interruption (``cli.interrupted``) may write afterwards (a
    note of where to resume), and a later command in the process starts clean."""
    out = tmp_path / "note.txt"

    def main(argv):
        _signal_inside_callback(signal.SIGINT)
        status = cli.interrupted("cmd", KeyboardInterrupt(), "resume with --resume")
        files.atomic_write(out, "resume here")
        return status

    assert cli.run(main, [], prog="cmd") == 130
    assert out.read_text() == "resume here"
    files.interruption_arrived(KeyboardInterrupt())  # left over from an earlier command
    assert cli.run(lambda argv: files.atomic_write(tmp_path / "b.txt", "b") and 0, []) == 0
    assert (tmp_path / "b.txt").read_text() == "b"


def test_sigterm_as_interrupt_records_both_signals(tmp_path):
    out = tmp_path / "x.txt"
    with cli.sigterm_as_interrupt():
        _signal_inside_callback(signal.SIGINT)
        with pytest.raises(KeyboardInterrupt):
            files.atomic_write(out, "x")
    assert not out.exists()
    files.interruption_handled()
