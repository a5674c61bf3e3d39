"""Progress bars that suit their stream: tqdm on a terminal, a plain line every few seconds
elsewhere (a log file, a pipe, CI), never a stream of carriage-return redraws in a file."""

from __future__ import annotations

import sys

LOG_INTERVAL_S = 10.0  # at most one line this often when the stream is not a terminal
TTY_INTERVAL_S = 0.1


class _Lines:
    """A file-like for tqdm: each redraw becomes one line (its carriage returns dropped)."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text: str) -> int:
        text = text.replace("\r", "").strip("\n")
        if text.strip():
            self.stream.write(text + "\n")
        return len(text)

    def flush(self) -> None:
        self.stream.flush()


def progress_bar(total: int, *, desc: str | None = None, unit: str = "it", enabled=True, **kw):
    """A tqdm bar over ``total`` on stderr (``disable`` when not ``enabled``): redrawn on a
    terminal, one line at most every ``LOG_INTERVAL_S`` seconds otherwise."""
    from tqdm import tqdm

    stream = sys.stderr
    tty = bool(getattr(stream, "isatty", lambda: False)())
    if tty:
        kw.setdefault("dynamic_ncols", True)
    else:
        kw.setdefault("file", _Lines(stream))
        kw.setdefault("ascii", True)
        kw.setdefault("ncols", 100)
    kw.setdefault("mininterval", TTY_INTERVAL_S if tty else LOG_INTERVAL_S)
    if not tty:
        kw["maxinterval"] = max(kw.get("maxinterval", 0.0), kw["mininterval"])
    return tqdm(total=total, desc=desc, unit=unit, disable=not enabled, **kw)
