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


def test_the_vector_floor_is_the_counted_right_hand_sides_at_their_cost(monkeypatch):
    doc = _speed_doc()
    ref = {
        "targets": {"vector_256_serial_vs_ref": {"target": 1.5}},
        "median_steps_per_cpu_s": {"ref": {"vector_256_serial": 100_000.0}},
    }
    monkeypatch.setattr(doc, "_load", lambda name: ref)
    terms = {
        "derivative_us": {
            "full model": {"released": 2.5, "engaged": 1.5},
            "body flow field off": {"released": 1.25, "engaged": 0.75},
        },
        "assemblies_per_env_step": {
            "random": {"total_per_step": 5.0, "per_step": {"RK4 stages 2-4": 3.3}}
        },
        "whole": {
            "median": {
                "full model": {
                    "vector256_serial_us_per_env_step": 14.0,
                    "vector256_serial_kernel_us_per_env_step": 12.0,
                }
            }
        },
    }
    (text, blank) = doc._vector_floor(terms)
    assert blank == ""
    # 5 right-hand sides of 2 us against 1e6 / (1.5 x 100,000) = 6.7 us per env-step
    for figure in ("model's 14.0 us per env-step above, the batch's compiled step (its call and output arrays, timed inside the vector env) takes 12.0 us, 1.80x the target's 6.7 us before the Python side (2.0 us)", "takes 5.00 right-hand sides", "4.40 for its 1.10 RK4", "One costs 2.00 us", "(released 2.50, engaged 1.50; 1.00 us without", "field): 10.0 us per env-step", "at most 1.33 us, 0.67x today's", "four per step, 8.0 us, itself more than the target."):  # fmt: skip
        assert figure in text, figure
    terms["derivative_us"]["full model"] = {"released": 1.0, "engaged": 1.0}
    assert "four per step, 4.0 us, and leave 2.7 us for the rest." in doc._vector_floor(terms)[0]
    del terms["whole"]["median"]["full model"]["vector256_serial_kernel_us_per_env_step"]
    assert doc._vector_floor(terms) == []
    del terms["derivative_us"]
    assert doc._vector_floor(terms) == []


def test_speed_doc_parses_its_arguments_before_it_writes(monkeypatch, tmp_path, capsys):
    """``--help`` only prints and an unknown flag is refused (exit status 2): neither writes
    the page; ``--check`` reports a stale page with exit status 1 and writes nothing."""
    doc = _speed_doc()
    page = tmp_path / "speed.md"
    monkeypatch.setattr(doc, "PAGE", page)
    for argv, code in ((["--help"], 0), (["--chek"], 2)):
        try:
            status = doc.main(argv)
        except SystemExit as e:
            status = e.code
        assert status == code, argv
        assert not page.exists(), argv
    assert "--chek" in capsys.readouterr().err
    assert doc.main(["--check"]) == 1 and not page.exists()
    assert doc.main([]) == 0 and page.read_text() == doc.page()
    assert doc.main(["--check"]) == 0
