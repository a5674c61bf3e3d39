"""All-or-nothing outputs of a command (the benchmark's ``--json``, ``--csv``, ``--plots``, ...).

:class:`StagedOutputs` writes every output to a temporary sibling of its target first (the
atomic writers' rule of :mod:`deploy_env.files`: ``.NAME.XXXX.tmp`` beside it, so that the final
move is one ``os.replace`` on one file system), and moves them all into place only once every
one is written.  The move is done with SIGINT and SIGTERM held back: an interruption that
arrives meanwhile undoes it (the files it replaced are restored from hard links taken just
before) and is raised after.  On any failure or interruption before that, the temporary files
and the directories the command created for its outputs are removed: nothing is left.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import tempfile
import threading
from pathlib import Path

from deploy_env.files import (
    check_output_dir,
    check_output_path,
    file_mode,
    raise_arrived_interruption,
)

_SIGNALS = {signal.SIGINT, signal.SIGTERM}


@contextlib.contextmanager
def _signals_held():
    """SIGINT and SIGTERM held back in the block: their Python handlers replaced by one that
    records them (a signal mask would not do: the kernel hands a process's signal to any of
    its threads that does not block it), then restored, and a signal recorded raised again
    (its own handler runs).  Yields the list of the signals recorded."""
    caught: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return

    def hold(signum, frame):
        caught.append(signum)

    previous = {s: signal.signal(s, hold) for s in _SIGNALS}
    try:
        yield caught
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        if caught:
            signal.raise_signal(caught[0])


def _pending(caught: list[int]) -> KeyboardInterrupt | None:
    """The interruption that is waiting, if any: a signal held back, or one that a callback
    from C dropped (recorded by :mod:`deploy_env.cli`'s handlers, where they record it)."""
    if caught:
        return KeyboardInterrupt()  # raised by its own handler once the block is left
    try:
        raise_arrived_interruption()
    except KeyboardInterrupt as e:
        return e
    return None


class StagedOutputs:
    """The outputs of one command, staged then moved into place together.

    ``with StagedOutputs() as out: out.write(path, data, what); out.path(path, what)`` (a
    temporary path to hand a writer that takes a path); leaving the block normally commits
    (:meth:`commit`), an exception (KeyboardInterrupt too) discards (:meth:`discard`).
    ``committed`` says whether the outputs are in place; ``report`` (optional) is called with
    the targets once they are (signals still held back), so that every "wrote ..." line it
    prints is true: an interruption that arrives while it prints leaves the outputs, complete,
    and is raised after it.
    """

    def __init__(self, report=None):
        self._report = report  # called with the targets once they are in place (signals held)
        self._staged: list[tuple[Path, Path, str]] = []  # (temporary, target, what)
        self._created: list[Path] = []  # directories made for the outputs, outermost first
        self.committed = False

    def __enter__(self) -> StagedOutputs:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.discard()

    def directory(self, path, what: str) -> Path:
        """``path`` as an output directory, made (and its missing parents) if absent; the
        directories made are removed again if the command fails."""
        d = check_output_dir(path, what)
        missing = []
        anc = d
        while not os.path.lexists(anc) and anc != anc.parent:
            missing.append(anc)
            anc = anc.parent
        for m in reversed(missing):
            m.mkdir()
            self._created.append(m)
        return d

    def path(self, target, what: str, suffix: str = "") -> Path:
        """A new temporary file beside ``target`` (checked as an output) that becomes
        ``target`` when the outputs are committed."""
        p = check_output_path(target, what)
        self.directory(p.parent, what)
        fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=suffix or ".tmp")
        os.close(fd)
        self._staged.append((Path(tmp), p, what))
        return Path(tmp)

    def write(self, target, data: str | bytes, what: str) -> Path:
        """Stage ``data`` (text is UTF-8 encoded) for ``target``."""
        tmp = self.path(target, what)
        tmp.write_bytes(data.encode() if isinstance(data, str) else data)
        return tmp

    @property
    def targets(self) -> list[Path]:
        return [p for _, p, _ in self._staged]

    def commit(self) -> None:
        """Move every staged file into place, in the order staged (signals held back); on an
        error or an interruption meanwhile, undo the moves and discard, then raise it."""
        with _signals_held() as caught:
            done: list[tuple[Path, Path | None]] = []
            try:
                for tmp, p, what in self._staged:
                    check_output_path(p, what)  # not replaced by a link or a device meanwhile
                    backup = None
                    if os.path.lexists(p):
                        backup = tmp.with_name(tmp.name + ".old")
                        try:
                            os.link(p, backup)
                        except OSError:  # no hard links here: a copy
                            shutil.copy2(p, backup)
                    os.chmod(tmp, file_mode(p))
                    os.replace(tmp, p)
                    done.append((p, backup))
                interrupted = _pending(caught)  # the commit point
            except BaseException:
                self._undo(done)
                self.discard()
                raise
            if interrupted is not None:
                self._undo(done)
                self.discard()
            else:
                for _, backup in done:
                    if backup is not None:
                        with contextlib.suppress(OSError):
                            backup.unlink()
                self.committed = True
                if self._report is not None:  # "wrote ...", true from here on
                    self._report(self.targets)
        # a signal held back during the moves was raised again on leaving the block (its
        # handler raises): the moves were undone, nothing is written.  One held back while the
        # outputs were reported is raised too, and the outputs, complete, stay.
        if interrupted is not None:
            raise interrupted

    @staticmethod
    def _undo(done) -> None:
        for p, backup in reversed(done):
            with contextlib.suppress(OSError):
                if backup is not None:
                    os.replace(backup, p)
                else:
                    p.unlink()

    def discard(self) -> None:
        """Remove every staged file and every directory made for the outputs (when empty)."""
        with _signals_held():
            for tmp, _, _ in self._staged:
                for f in (tmp, tmp.with_name(tmp.name + ".old")):
                    with contextlib.suppress(FileNotFoundError):
                        f.unlink()
            for d in reversed(self._created):
                with contextlib.suppress(OSError):
                    d.rmdir()
            self._staged.clear()
            self._created.clear()
