"""``python -m deploy_env.figures`` writes its figures and key numbers all or none."""

from __future__ import annotations

from pathlib import Path

import pytest

from deploy_env.outputs import StagedOutputs
from deploy_env.paper import plots, report

FIGURE_FUNCTIONS = [
    "fig1_no_sidewind",
    "fig4_max_sidewind",
    "fig5_deployment_time",
    "fig6_lock_impulse",
    "fig7_peak_roll",
    "fig2_hinge_angles",
    "fig3_impulse_vs_launch_speed",
    "fig8_head_back_wind",
]
FIGURES = {k: None for k in ("fig1", "fig2", "fig3", "fig4", "figs5_7", "fig8")}


def _fake_figures(monkeypatch, interrupt_at: int | None):
    """Each figure function writes a few bytes to its path; the one at ``interrupt_at`` is
    interrupted (as a SIGINT while drawing)."""
    for k, name in enumerate(FIGURE_FUNCTIONS):

        def draw(data, path, k=k, name=name):
            if k == interrupt_at:
                raise KeyboardInterrupt
            Path(path).write_bytes(name.encode())

        monkeypatch.setattr(plots, name, draw)
    monkeypatch.setattr(report, "markdown", lambda numbers: "key numbers")


def _run(out: Path) -> None:
    with StagedOutputs() as stage:
        stage.directory(out, "--out")
        plots.draw(FIGURES, out, stage)
        report.write({"run_time_s": 1.0}, out, stage)


def test_an_interruption_while_drawing_leaves_a_new_directory_out(monkeypatch, tmp_path):
    out = tmp_path / "new" / "figures"
    _fake_figures(monkeypatch, interrupt_at=4)
    with pytest.raises(KeyboardInterrupt):
        _run(out)
    assert list(tmp_path.iterdir()) == []  # neither the directory nor a temporary file


def test_an_interruption_while_drawing_keeps_the_old_figures(monkeypatch, tmp_path):
    out = tmp_path / "figures"
    _fake_figures(monkeypatch, interrupt_at=None)
    _run(out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert len(before) == len(FIGURE_FUNCTIONS) + 2  # the figures and key_numbers.{json,md}
    (out / "fig1_no_sidewind.png").write_bytes(b"old")
    before["fig1_no_sidewind.png"] = b"old"
    _fake_figures(monkeypatch, interrupt_at=6)
    with pytest.raises(KeyboardInterrupt):
        _run(out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
