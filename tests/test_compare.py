"""agents.benchmark.compare: the paired comparison of two policies of one benchmark run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents import stats
from agents.benchmark.compare import main, paired_comparison


def fake_run(tmp_path, n=40):
    rng = np.random.default_rng(0)

    def runs(k, shift, p):
        return [
            [
                {"return": float(rng.normal(shift)), "success": bool(rng.random() < p)}
                for _ in range(n)
            ]
            for _ in range(k)
        ]

    episodes = {"best-constant": runs(1, 0.0, 0.8), "a": runs(3, 1.0, 0.95), "b": runs(2, 0.9, 0.9)}
    path = tmp_path / "bench.json"
    path.write_text(json.dumps({"results": {"episodes": episodes}}))
    return path, episodes


def test_the_difference_is_the_benchmarks_paired_interval(tmp_path, capsys):
    path, episodes = fake_run(tmp_path)
    out = main([str(path), "a", "b", "--bootstrap-reps", "500"])
    x = np.array([[r["return"] for r in run] for run in episodes["a"]])
    y = np.array([[r["return"] for r in run] for run in episodes["b"]])
    point, ci = stats.paired_difference_interval(x, y, reps=500, seed=0)
    assert out["return"] == (point, ci, stats.verdict(ci))
    assert point == pytest.approx(x.mean() - y.mean())
    s = out["success"][0]
    sx = np.mean([[r["success"] for r in run] for run in episodes["a"]])
    sy = np.mean([[r["success"] for r in run] for run in episodes["b"]])
    assert s == pytest.approx(sx - sy)
    printed = capsys.readouterr().out
    assert "a (3 runs) minus b (2 runs), 40 scenarios" in printed and "return" in printed
    # a large shift wins, its negation loses
    assert paired_comparison(episodes, "a", "best-constant", reps=500)["return"][2] == "wins"
    assert paired_comparison(episodes, "best-constant", "a", reps=500)["return"][2] == "loses"


@pytest.mark.parametrize(
    "argv, words",
    [
        (["a", "nothere"], "no policy 'nothere' in the run; it has ['a', 'b', 'best-constant']"),
        (
            ["a", "b", "--bootstrap-reps", "0"],
            "--bootstrap-reps: must be an integer in [100, 100000]",
        ),
    ],
)
def test_bad_arguments_are_one_line(tmp_path, capsys, argv, words):
    path, _ = fake_run(tmp_path)
    with pytest.raises(SystemExit) as err:
        main([str(path), *argv])
    assert err.value.code == 2
    line = capsys.readouterr().err.strip()
    assert "\n" not in line and words in line


def test_not_a_benchmark_json(tmp_path, capsys):
    bad = tmp_path / "x.json"
    bad.write_text("[1, 2]")
    with pytest.raises(SystemExit):
        main([str(bad), "a", "b"])
    assert "not a benchmark --json" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main([str(tmp_path / "missing.json"), "a", "b"])
    assert "missing.json: cannot be read" in capsys.readouterr().err


def union_results(sha="abc"):
    def rec(ok, failure="roll_limit"):
        return {"return": 1.0 if ok else -10.0, "success": ok, "failure": None if ok else failure}

    scenarios = [{"seed": 10 + i, "wind": [0.0, float(i), 0.0]} for i in range(4)]
    a = {  # two runs: together they complete scenarios 0, 1, 2
        "scenario_set": {"sha256": sha},
        "scenarios": scenarios,
        "episodes": {
            "p": [
                [rec(True), rec(False), rec(False), rec(False)],
                [rec(False), rec(True), rec(False), rec(False, "deadline")],
            ]
        },
    }
    b = {
        "scenario_set": {"sha256": sha},
        "scenarios": scenarios,
        "episodes": {"q": [[rec(False), rec(False), rec(True), rec(False)]]},
    }
    return a, b


def test_union_counts_what_some_run_completes(tmp_path, capsys):
    from agents.benchmark.union import completed_by_any
    from agents.benchmark.union import main as union_main

    a, b = union_results()
    out = completed_by_any([a, b])
    assert out["completed"] == 3 and out["scenarios"] == 4
    assert out["per_policy"] == {"p": 2, "q": 1}
    assert [s["index"] for s in out["never"]] == [3]
    assert out["never"][0]["seed"] == 13
    assert out["never"][0]["failures"] == {"deadline": 1, "roll_limit": 2}
    assert completed_by_any([a])["completed"] == 2
    paths = []
    for name, r in (("a", a), ("b", b)):
        paths.append(tmp_path / f"{name}.json")
        paths[-1].write_text(json.dumps({"results": r}))
    union_main([str(p) for p in paths])
    printed = capsys.readouterr().out
    assert "completed by some run: 3 of 4" in printed and "#3 seed 13" in printed
    other = dict(b, scenario_set={"sha256": "zzz"})
    paths[1].write_text(json.dumps({"results": other}))
    with pytest.raises(SystemExit) as err:
        union_main([str(p) for p in paths])
    assert err.value.code == 2
    assert "different scenario sets" in capsys.readouterr().err
