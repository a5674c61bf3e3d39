"""Writing output files safely: one atomic-write helper for the whole project.

* :func:`check_output_path` refuses a path that exists and is not a regular file (a directory, a
  symlink, a device node, a FIFO), a path one of whose directories (as written) is a symbolic
  link, and a path whose nearest existing ancestor is not a writable directory, with a message
  that names the path and what it is; :func:`check_output_dir` is the same for a directory.
* :func:`check_outputs` is the rule of every command's outputs, checked before any work: each
  passes the checks above, no two are one file, and none is one of the command's inputs or lies
  inside an input directory (a run directory that is read, for instance).
* :func:`atomic_write` writes to a temporary file beside the target and ``os.replace``s it over
  the target: a reader never sees half a file, and an interrupted write (SIGINT, SIGTERM,
  SIGKILL) leaves the previous file untouched.  The new file keeps the mode of the file it
  replaces (else 0o666 less the umask, not mkstemp's 0o600).
* :func:`atomic_path` is the same for writers that take a path (``torch.save``, ``Image.save``,
  SB3's ``model.save``); :class:`deploy_env.outputs.StagedOutputs` is the same for the several
  outputs of one command, all or none.
* An interruption that was dropped does not write either: Python raises SIGINT's
  ``KeyboardInterrupt`` (and :mod:`deploy_env.cli`'s SIGTERM) in the main thread wherever it
  is, and where that is a Python callback called from C (numba's compiler calls its object
  cache through ctypes), ctypes prints the exception and drops it, and the command would go on
  to write its outputs.  The handlers of :mod:`deploy_env.cli` record the interruption
  (:func:`interruption_arrived`) until a command reports it (:func:`interruption_handled`),
  and :func:`atomic_path` raises it again instead of replacing its file.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = [
    "OutputPathError",
    "check_output_path",
    "check_output_dir",
    "check_outputs",
    "atomic_write",
    "atomic_path",
    "file_mode",
    "path_kind",
]


class OutputPathError(ValueError):
    """An output path that cannot (or must not) be written."""


def path_kind(mode: int) -> str:
    """What a path of this ``st_mode`` is, in words (``"a FIFO"``, ``"a directory"``, ...)."""
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISLNK, "a symbolic link"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _symlinked_directory(p: Path) -> Path | None:
    """The outermost directory named in ``p`` (as written, not resolved) that is a symbolic
    link, else None."""
    for anc in reversed(p.parents):
        if str(anc) not in (".", anc.anchor) and os.path.islink(anc):
            return anc
    return None


def _writable_ancestor(p: Path, what: str, start: Path) -> None:
    anc = start
    while not anc.exists():
        if anc == anc.parent:
            break
        anc = anc.parent
    if not anc.is_dir():
        raise OutputPathError(f"{what} {p}: {anc} is not a directory")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise OutputPathError(f"{what} {p}: the directory {anc} is not writable")


def _lstat(p: Path, what: str):
    try:
        return os.lstat(p)
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as e:
        raise OutputPathError(f"{what} {p}: cannot be inspected: {e.strerror or e}") from None


def _no_symlinked_directory(p: Path, what: str) -> None:
    link = _symlinked_directory(p)
    if link is not None:
        raise OutputPathError(
            f"{what} {p}: its directory {link} is a symbolic link; give a path without links"
        )


def check_output_path(path: str | os.PathLike, what: str = "output") -> Path:
    """The path, if it is a regular file or does not exist and its parent can be created/written.

    Raises :class:`OutputPathError` ("<what> <path>: is a symbolic link; give a regular file
    path") otherwise, and when a directory named in the path is a symbolic link (a write there
    would land elsewhere).  Nothing is written.
    """
    p = Path(path)
    st = _lstat(p, what)
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise OutputPathError(f"{what} {p}: is {path_kind(st.st_mode)}; give a regular file path")
    _no_symlinked_directory(p, what)
    _writable_ancestor(p, what, p.parent)
    if st is not None and not os.access(p, os.W_OK):
        raise OutputPathError(f"{what} {p}: the file is not writable")
    return p


def check_output_dir(path: str | os.PathLike, what: str = "output") -> Path:
    """The path, if it is a directory (not a link) or can be created (nothing written); else
    :class:`OutputPathError` naming ``what`` and the path."""
    p = Path(path)
    st = _lstat(p, what)
    if st is not None and not stat.S_ISDIR(st.st_mode):
        kind = "a file" if stat.S_ISREG(st.st_mode) else path_kind(st.st_mode)
        raise OutputPathError(
            f"{what} {p}: exists and is not a directory ({kind}); give a directory path"
        )
    _no_symlinked_directory(p, what)
    _writable_ancestor(p, what, p if st is not None else p.parent)
    return p


def _real(path) -> str:
    return os.path.realpath(os.path.abspath(path))


def _same_file(a: str, b: str) -> bool:
    if a == b:
        return True
    try:
        return os.path.samefile(a, b)  # a hard link, a bind mount
    except OSError:
        return False


def check_outputs(outputs, inputs=(), dirs=()) -> None:
    """The rule of a command's outputs, before any work (:class:`OutputPathError` naming the
    flags and the path otherwise):

    * ``outputs``, ``(what, path)`` pairs of the files written (None paths skipped), each passes
      :func:`check_output_path`; ``dirs``, the same for the directories written into
      (:func:`check_output_dir`);
    * no two outputs are one file;
    * no output is one of ``inputs`` (``(what, path)`` pairs of the files and directories read)
      nor lies inside an input that is a directory (every file of a run directory is an input).
    """
    outputs = [(w, Path(p)) for w, p in outputs if p is not None]
    dirs = [(w, Path(p)) for w, p in dirs if p is not None]
    inputs = [(w, Path(p)) for w, p in inputs if p is not None]
    for what, p in dirs:
        check_output_dir(p, what)
    for what, p in outputs:
        check_output_path(p, what)
    seen: dict[str, str] = {}
    for what, p in outputs:
        real = _real(p)
        for other_real, other in seen.items():
            if _same_file(real, other_real):
                raise OutputPathError(f"{what} {p}: is also the output {other}; give two paths")
        seen[real] = f"{what} {p}"
    for what, p in dirs + outputs:
        real = _real(p)
        for in_what, q in inputs:
            q_real = _real(q)
            if _same_file(real, q_real):
                raise OutputPathError(
                    f"{what} {p}: is the input {in_what} {q}; an output must not replace an input"
                )
            if os.path.isdir(q_real) and real.startswith(q_real.rstrip(os.sep) + os.sep):
                raise OutputPathError(
                    f"{what} {p}: lies inside the input {in_what} {q}; write elsewhere"
                )


def file_mode(path: Path) -> int:
    """The mode of an existing file, else 0o666 less the umask."""
    try:
        return os.stat(path).st_mode & 0o777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


_ARRIVED: list[BaseException] = []
"""The interruption that arrived and was not yet reported (at most one)."""


def interruption_arrived(err: BaseException) -> None:
    """Record ``err``, the interruption a signal handler is raising."""
    _ARRIVED[:] = [err]


def interruption_handled() -> None:
    """The recorded interruption was reported (or a new command starts): forget it."""
    _ARRIVED.clear()


def raise_arrived_interruption() -> None:
    """Raise the recorded interruption again, if one arrived and was not reported."""
    if _ARRIVED:
        raise _ARRIVED[0]


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, what: str = "output", suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on normal exit it replaces ``path`` atomically.

    ``suffix`` is given to the temporary name for writers that pick a format by extension.  On an
    exception (KeyboardInterrupt and SystemExit too) the temporary file is removed and ``path``
    is untouched.
    """
    p = check_output_path(path, what)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=suffix or ".tmp")
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        raise_arrived_interruption()  # one that a callback from C dropped meanwhile
        check_output_path(p, what)  # still not replaced by a link or a device meanwhile
        os.chmod(tmp_path, file_mode(p))
        os.replace(tmp_path, p)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()


def atomic_write(path: str | os.PathLike, data: str | bytes, what: str = "output") -> Path:
    """Write ``data`` (text is UTF-8 encoded) to ``path`` atomically; returns the path."""
    with atomic_path(path, what) as tmp:
        tmp.write_bytes(data.encode() if isinstance(data, str) else data)
    return Path(path)
