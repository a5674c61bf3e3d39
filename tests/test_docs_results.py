"""The user-facing documents: docs/results.md and the README's headline tables are the ones
scripts/results_doc.py generates from the committed files under results/; every results/ path
and every local link the documents cite exists; the README is a short guide in the
newcomer's order."""

from __future__ import annotations

import glob
import json
import re
from pathlib import Path

import pytest
from scripts_module import load_script

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _results_doc():
    return load_script("results_doc")


def test_results_page_and_readme_block_are_generated_from_the_committed_results():
    doc = _results_doc()
    assert any((ROOT / "results" / "benchmark").glob("*.json.gz"))
    assert doc.PAGE.read_text() == doc.page()
    assert doc.README.read_text() == doc.readme_text()


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_every_results_path_and_local_link_a_document_cites_exists(path):
    text = path.read_text()
    cited = set(re.findall(r"(?<![\w/.])results/[\w./*{},-]*[\w*]", text))
    for name in cited:
        pattern = re.sub(r"\{([^}]*)\}", "*", name)
        assert glob.glob(str(ROOT / pattern)), f"{path.name} cites {name}, not in the repository"
    for target in re.findall(r"\]\(([^)#\s]+)\)", text):
        if "://" in target:
            continue
        assert (path.parent / target).exists(), f"{path.name} links {target}, which is missing"


def test_the_readme_is_a_guide_in_the_newcomers_order():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 250, len(lines)
    assert lines[2:6] == ["```bash", lines[3], lines[4], "```"]
    assert lines[3].startswith("make train") and lines[4].startswith("make test")
    heads = {h: i for i, h in enumerate(lines) if h.startswith("## ")}
    order = ["## Install", "## Quick start", "## The environment", "## Results", "## Extending"]
    at = [heads[h] for h in order]
    assert at == sorted(at), heads
    assert heads["## Install"] < 40 and heads["## Quick start"] < 60
    assert heads["## The environment"] < 100 and heads["## Results"] < 150
    text = "\n".join(lines)
    assert not re.search(r"\bissue \d+|\b[0-9a-f]{7,40}\b(?![\w.])", text), "history in README"


def test_a_studys_row_counts_its_trials_and_takes_the_best_completed_one(tmp_path):
    doc = _results_doc()
    (tmp_path / "trials.csv").write_text(
        "trial,state,value,seconds,source\n"
        "0,complete,3.5,100,defaults\n"
        "1,pruned,4.5,50,sampler\n"  # a pruned trial's value is not the study's best
        "2,complete,4.0,200,sampler\n"
        "3,fail,nan,10,sampler\n"
    )
    (tmp_path / "rescore.txt").write_text(
        "validation-random-v2 scenarios 200..1199 ...: 3.8000\n"
        "trial   0 (defaults): study value 3.5000, fresh 3.6000, vs best constant -0.2000 "
        "[-0.3000, -0.1000]\n"
        "trial   2 (sampler): study value 4.0000, fresh 3.9000, vs best constant +0.1000 "
        "[+0.0100, +0.2000], vs defaults +0.3000 [+0.1000, +0.5000]\n"
    )
    row = doc.study_row("a2c", tmp_path)
    assert row == (
        "| A2C | 2 / 1 / 1 | 0.10 | 3.500 | 2: 4.000 | +0.500 | 3.900 | "
        "+0.1000 [+0.0100, +0.2000] | +0.3000 [+0.1000, +0.5000] |"
    )
    (tmp_path / "rescore.txt").unlink()
    assert doc.study_row("a2c", tmp_path).endswith("| +0.500 | - | - | - |")


def test_the_readme_keeps_ppo_and_the_best_other_algorithm():
    doc = _results_doc()

    def row(label, ret):
        return {"label": label, "metrics": {"return": {"mean": ret}}}

    policies = [
        row("best-constant", 4.0),
        row("ppo:runs/sweep/random/ppo/seed*/best", 4.5),
        row("ppo:runs/sweep/random/ppo/seed*", 4.4),
        row("a2c:runs/sweep/random/a2c/seed*/best", 4.2),
        row("a2c:runs/sweep/random/a2c/seed*", 4.9),  # a final model's row never counts
        row("dqn:runs/sweep/random/dqn/seed*/best", 4.3),
        row("ppo:runs/distill/random/seed0", 4.6),
        row("oracle", 4.1),
    ]
    kept = [p["label"] for p in doc.readme_rows(policies)]
    assert kept == [
        "best-constant",
        "ppo:runs/sweep/random/ppo/seed*/best",
        "dqn:runs/sweep/random/dqn/seed*/best",
        "ppo:runs/distill/random/seed0",
        "oracle",
    ]
    assert [p["label"] for p in doc.readme_rows(policies[:3])] == [
        policies[0]["label"],
        policies[1]["label"],
    ]


def test_a_resumed_run_without_its_earlier_cpu_is_marked_a_lower_bound():
    doc = _results_doc()

    def run(resumed, carried):
        results = {} if carried is None else {"resumed_cpu_seconds": carried}
        return {"config": {"resumed": resumed}, "results": results}

    assert not doc.cpu_undercounted(run(None, None))  # never resumed
    assert not doc.cpu_undercounted(run(["2026-12-24T05:50:02"], 169.2))  # carried over
    assert doc.cpu_undercounted(run(["2026-12-24T05:50:02"], 0.0))
    assert doc.cpu_undercounted(run(["2026-12-24T03:44:27"], None))  # records before the carry
    groups = {
        d.parent.relative_to(doc.RESULTS / "runs").parts
        for d in (doc.RESULTS / "runs").glob("*/*/seed*")
    }
    flagged = [g for g in groups if any(doc.cpu_undercounted(r) for r in doc.runs(g[0], g[1]))]
    page = (ROOT / "docs" / "results.md").read_text()
    assert page.count("are lower bounds") == len(flagged)


def test_copy_runs_checks_every_record_before_it_writes(monkeypatch, tmp_path):
    """``--copy-runs`` refuses a missing sweep, a sweep without a complete run and a record
    that is not JSON, each before anything is written; ``--check`` with it is refused."""
    doc = _results_doc()
    results = tmp_path / "results"
    monkeypatch.setattr(doc, "RESULTS", results)
    sweep = tmp_path / "sweep"
    with pytest.raises(ValueError, match="not a directory"):
        doc.copy_runs(sweep)
    sweep.mkdir()
    with pytest.raises(ValueError, match="no complete run"):
        doc.copy_runs(sweep)
    for seed, body in ((0, '{"a": 1}'), (1, "{not json")):
        run = sweep / "random" / "ppo" / f"seed{seed}"
        run.mkdir(parents=True)
        (run / "config.json").write_text(json.dumps({"seed": seed}))
        (run / "results.json").write_text(body)
    with pytest.raises(ValueError, match=r"seed1/results.json"):
        doc.copy_runs(sweep)
    assert not results.exists()  # nothing copied: the bad record was found first
    (sweep / "random" / "ppo" / "seed1" / "results.json").write_text('{"b": 2}')
    assert doc.copy_runs(sweep) == 2
    copied = results / "runs" / "random" / "ppo" / "seed1" / "results.json"
    assert copied.read_text() == '{"b": 2}'
    with pytest.raises(SystemExit) as e:
        doc.main(["--check", "--copy-runs", str(sweep)])
    assert e.value.code == 2
