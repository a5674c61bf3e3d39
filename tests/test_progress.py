"""Progress bars on a stream that is not a terminal: plain lines, a few of them."""

from __future__ import annotations

import io
import sys

from agents import progress


def test_a_log_file_gets_a_line_at_most_every_interval(monkeypatch):
    """10,000 updates in well under the interval: the log holds the opening and the closing
    line only (no carriage-return redraws); with a zero interval every redraw is its own
    line."""
    log = io.StringIO()
    monkeypatch.setattr(sys, "stderr", log)
    with progress.progress_bar(10_000, desc="validation", unit="ep") as bar:
        for _ in range(10_000):
            bar.update(1)
    text = log.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert 1 <= len(lines) <= 3, lines
    assert "10000/10000" in lines[-1] and lines[-1].startswith("validation")
    log = io.StringIO()
    monkeypatch.setattr(sys, "stderr", log)
    monkeypatch.setattr(progress, "LOG_INTERVAL_S", 0.0)
    with progress.progress_bar(5, unit="ep", miniters=1) as bar:
        for _ in range(5):
            bar.update(1)
    assert len(log.getvalue().splitlines()) >= 5


def test_disabled_writes_nothing(monkeypatch):
    log = io.StringIO()
    monkeypatch.setattr(sys, "stderr", log)
    with progress.progress_bar(10, enabled=False) as bar:
        bar.update(10)
    assert log.getvalue() == ""
