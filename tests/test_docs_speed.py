"""docs/speed.md is the page scripts/speed_doc.py generates from the committed results."""

from __future__ import annotations

from pathlib import Path

from scripts_module import load_script

ROOT = Path(__file__).resolve().parents[1]


def _speed_doc():
    return load_script("speed_doc")


def test_speed_page_is_generated_from_the_committed_results():
    doc = _speed_doc()
    assert doc.RESULTS.is_dir() and any(doc.RESULTS.glob("*.json"))
    assert doc.PAGE.read_text() == doc.page()


def test_every_results_file_the_speed_page_names_exists():
    text = (ROOT / "docs" / "speed.md").read_text()
    named = {w.strip("`,.;:()") for w in text.split() if "results/speed/" in w}
    files = {name for name in named if name.endswith(".json")}
    assert len(files) >= 5, named
    for name in files:
        assert (ROOT / name).is_file(), name
