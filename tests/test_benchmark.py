"""Scenario sets and the benchmark CLI: determinism, sizes, executors, bad input, outputs."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from agents import benchmark, scenarios
from agents.benchmark import cli, executors
from agents.evaluation import EPISODE_KEYS, evaluate, summarize
from agents.policies.fixed_gamma import FixedGamma
from agents.policies.search.oracle import best_constant, evaluate_oracle

TINY = ["--scenarios", "sidewind-sweep", "--episodes", "3", "--no-progress"]
TINY += ["--validation-episodes", "4"]
POLICIES = ["--policies", "fixed:0,60,120", "oracle", "--oracle-step", "60"]


# ------------------------------------------------------------------------------ scenario sets
def test_scenario_sets_sizes_and_contents():
    sweep = scenarios.load_scenarios("sidewind-sweep")
    assert len(sweep) == 41
    assert [s["wind"][1] for s in sweep] == [0.5 * k for k in range(41)]
    assert all(s["wind"][0] == 0.0 and s["wind"][2] == 0.0 for s in sweep)
    assert all(s["gust"] is None and s["turbulence"] is None for s in sweep)
    for name in scenarios.SCENARIO_SETS:
        sset = scenarios.load_scenarios(name)
        seeds = [s["seed"] for s in sset]
        assert seeds == [scenarios.seed_base(name) + k for k in range(len(sset))]
        assert min(seeds) >= scenarios.TRAINING_SEED_LIMIT
        assert scenarios.range_of(seeds[0]) == name == scenarios.range_of(seeds[-1])
    families = (("random", 15, 18), ("strong", 18, 25), ("gusty", 15, 18), ("note", 15, 18))
    for family, north, east in families:
        for name in (f"{family}-v2", f"validation-{family}-v2"):
            sset = scenarios.load_scenarios(name)
            assert len(sset) == 1000
            w = np.array([s["wind"] for s in sset])
            assert np.all(np.abs(w[:, 0]) <= north) and np.all(np.abs(w[:, 1]) <= east)
            assert np.abs(w[:, 1]).max() > 0.98 * east and np.all(w[:, 2] == 0)
            assert np.std(w[:, 1]) > 0.45 * east  # spread over the range, not a constant
            gusty = family == "gusty"
            assert all((s["gust"] is not None) == gusty for s in sset)
            assert all((s["turbulence"] is not None) == gusty for s in sset)
        assert scenarios.validation_set_for(f"{family}-v2") == f"validation-{family}-v2"
    assert scenarios.validation_set_for("sidewind-sweep") == "validation-random-v2"
    assert scenarios.validation_set_for("mine.csv") == "validation-random-v2"


@pytest.mark.slow
def test_scenario_sets_deterministic_and_shipped_copies_match():
    for name in scenarios.SCENARIO_SETS:
        a, b = scenarios.generate(name), scenarios.generate(name)
        assert a.scenarios == b.scenarios and a.digest == b.digest
        assert a.version == (1 if name == "sidewind-sweep" else 2)
        shipped = scenarios.read_file(scenarios.shipped_path(name))
        assert shipped.scenarios == a.scenarios and shipped.version == a.version
    assert scenarios.stale_shipped() == []
    assert scenarios.load_scenarios("sidewind-sweep-v1") == scenarios.load_scenarios(
        "sidewind-sweep"
    )
    first = scenarios.load_scenarios("gusty-v2")[:5]
    assert json.loads(json.dumps(first)) == first


def test_scenario_equals_the_environment_draw_of_its_seed():
    from deploy_env.envs.wing_deploy import WingDeployEnv

    for name, wind in (
        ("random-v2", None),
        ("validation-random-v2", None),
        ("gusty-v2", {"gust": True, "turbulence": True}),
        ("strong-v2", {"backwind": (-18.0, 18.0), "sidewind": (-25.0, 25.0)}),
    ):
        env = WingDeployEnv(wind=wind)
        for s in scenarios.load_scenarios(name)[:3]:
            _, info = env.reset(seed=s["seed"])
            drawn = info["scenario"]
            assert np.array_equal(drawn["wind"], s["wind"])
            if s["gust"] is None:
                assert drawn["gust"] is None and drawn["turbulence"] is None
            else:
                assert np.array_equal(drawn["gust"]["peak"], s["gust"]["peak"])
                assert drawn["gust"]["start"] == s["gust"]["start"]
                assert drawn["turbulence"] == s["turbulence"]


def test_training_seed_range():
    assert scenarios.check_training_seed(0) == 0
    assert scenarios.check_training_seed(10**9 - 1) == 10**9 - 1
    with pytest.raises(ValueError, match="reserved"):
        scenarios.check_training_seed(scenarios.seed_base("random-v2"))
    with pytest.raises(ValueError, match="training seed must be an integer"):
        scenarios.check_training_seed(True)


def test_user_files(tmp_path):
    p = tmp_path / "mine.csv"
    p.write_text(
        "name,wind_north,wind_east,launch_speed,gust_peak_north,gust_peak_east,gust_peak_down,"
        "gust_start,gust_half_length,turbulence_w20\n"
        "calm,0,0,30,,,,,,\n"
        "side,,12.5,,0,3,0,5,10,4\n"
    )
    s = scenarios.load_scenarios(p)
    assert s[0] == {
        "name": "calm",
        "wind": [0.0, 0.0, 0.0],
        "launch_speed": 30.0,
        "seed": scenarios.seed_base("user"),
    }
    assert s[1]["wind"] == [0.0, 12.5, 0.0] and s[1]["turbulence"] == {"w20": 4.0}
    assert s[1]["gust"] == {"peak": [0.0, 3.0, 0.0], "start": 5.0, "half_length": 10.0}
    j = tmp_path / "mine.json"
    j.write_text(json.dumps([{"seed": 7, "wind": [1, 2, 0]}, {"air_density": 1.0}]))
    assert scenarios.load_scenarios(j) == [
        {"seed": 7, "wind": [1, 2, 0]},
        {"air_density": 1.0, "seed": scenarios.seed_base("user") + 1},
    ]
    bad = tmp_path / "bad.csv"
    bad.write_text("wind_east,colour\n1,red\n")
    with pytest.raises(ValueError, match="unknown column.*colour"):
        scenarios.load_scenarios(bad)
    bad.write_text("wind_east\n99\n")
    with pytest.raises(ValueError, match="scenario 0.*wind"):
        scenarios.load_scenarios(bad)
    bad.write_text("gust_start\n3\n")
    with pytest.raises(ValueError, match="line 2: a gust needs"):
        scenarios.load_scenarios(bad)
    with pytest.raises(ValueError, match="unknown scenario set"):
        scenarios.load_scenarios("nope-v7")
    with pytest.raises(FileNotFoundError):
        scenarios.load_scenarios(tmp_path / "missing.json")


# ------------------------------------------------------------------------------ the CLI
def _run(tmp_path, *extra, name="out"):
    out = tmp_path / f"{name}.json"
    rc = benchmark.main([*POLICIES, *TINY, "--json", str(out), *extra])
    assert rc == 0
    return json.loads(out.read_text())


@pytest.mark.slow
def test_cli_end_to_end(tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\n{benchmark.README_START}\nold\n{benchmark.README_END}\ntail\n")
    files = {k: tmp_path / f for k, f in (("csv", "s.csv"), ("ep", "e.csv"), ("md", "t.md"))}
    doc = _run(
        tmp_path,
        "--executor",
        "serial",
        "--csv",
        str(files["csv"]),
        "--episodes-csv",
        str(files["ep"]),
        "--markdown",
        str(files["md"]),
        "--readme",
        str(readme),
        "--plots",
        str(tmp_path / "plots"),
        "--bootstrap-reps",
        "300",
    )
    res = doc["results"]
    assert set(doc) == {"results", "meta"} and "created" in doc["meta"]
    labels = [p["label"] for p in res["policies"]]
    assert labels == ["best-constant", "fixed:0", "fixed:60", "fixed:120", "oracle"]
    assert res["scenario_set"]["name"] == "sidewind-sweep" and res["scenario_set"]["count"] == 3
    scen = scenarios.load_scenarios("sidewind-sweep")[:3]
    assert res["scenarios"] == scen
    # the records are evaluate()'s, the summary summarize()'s
    direct = evaluate(FixedGamma(60), scen)
    assert res["episodes"]["fixed:60"] == [direct]
    p60 = res["policies"][2]
    ref = summarize(direct)
    assert p60["success_rate"]["value"] == ref["success_rate"]
    for m in benchmark.METRICS:
        assert p60["metrics"][m]["mean"] == pytest.approx(ref[m])
        lo, hi = p60["metrics"][m]["ci"]
        assert lo <= ref[m] + 1e-12 and ref[m] <= hi + 1e-12
    assert res["episodes"]["oracle"] == [evaluate_oracle(scen, step_deg=60)]
    assert all(r["gamma"] in (0.0, 60.0, 120.0) for r in res["episodes"]["oracle"][0])
    best = max(res["policies"][1:4], key=lambda p: p["metrics"]["return"]["mean"])
    assert res["best_fixed"] == best["label"]
    # the reference: the best constant of the 1-deg grid on the first 4 validation scenarios
    val = scenarios.load_scenarios("validation-random-v2")[:4]
    choice = best_constant(val)
    ref = res["reference"]
    assert ref["gamma_deg"] == choice["gamma_deg"] and len(ref["grid"]) == 121
    assert ref["returns"] == pytest.approx(choice["returns"])
    assert ref["chosen_on"]["name"] == "validation-random-v2" and ref["chosen_on"]["count"] == 4
    assert res["episodes"]["best-constant"] == [evaluate(FixedGamma(choice["gamma_deg"]), scen)]
    for p in res["policies"][1:]:
        pa = p["paired"]
        diff = [
            a["return"] - b["return"]
            for a, b in zip(
                res["episodes"][p["label"]][0], res["episodes"]["best-constant"][0], strict=False
            )
        ]
        assert pa["over"] == "best-constant"
        assert pa["return_difference"]["value"] == pytest.approx(np.mean(diff))
        lo, hi = pa["return_difference"]["ci"]
        assert lo <= np.mean(diff) + 1e-12 and np.mean(diff) <= hi + 1e-12
        assert pa["verdict"] == ("wins" if lo > 0 else "loses" if hi < 0 else "no difference")
        ds = [
            float(a["success"]) - float(b["success"])
            for a, b in zip(
                res["episodes"][p["label"]][0], res["episodes"]["best-constant"][0], strict=True
            )
        ]
        sd = pa["success_difference"]
        assert sd["value"] == pytest.approx(np.mean(ds))
        assert sd["ci"][0] <= np.mean(ds) + 1e-12 and np.mean(ds) <= sd["ci"][1] + 1e-12
    assert "paired" not in res["policies"][0]
    assert files["csv"].read_text().count("\n") == 6
    assert files["ep"].read_text().count("\n") == 1 + 5 * 3
    table = files["md"].read_text()
    assert "| `oracle` |" in table and table in readme.read_text()
    assert readme.read_text().startswith("# x\n") and readme.read_text().endswith("tail\n")
    for f in ("success_vs_sidewind.png", "best_gamma.png", "metric_distributions.png"):
        assert (tmp_path / "plots" / f).stat().st_size > 1000
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "out.json").stat().st_mode & 0o777 == 0o666 & ~umask  # not mkstemp's 0600
    # a second run: the same results (the meta block differs only)
    again = _run(tmp_path, "--executor", "serial", "--bootstrap-reps", "300", name="again")
    assert benchmark.results_equal(doc, again)
    assert "| `fixed:60` |" in capsys.readouterr().out


EXECUTOR_ARGS = ["--shard-episodes", "2", "--bootstrap-reps", "200", "--stats-backend", "scipy"]


@pytest.mark.slow
def test_process_pool_gives_the_serial_results(tmp_path):
    serial = _run(tmp_path, "--executor", "serial", *EXECUTOR_ARGS, name="serial")
    pool = _run(tmp_path, "--executor", "process", "--workers", "2", *EXECUTOR_ARGS, name="pool")
    assert pool["meta"]["units"] > 4 and pool["meta"]["executor"] == "process"
    assert serial["results"] == pool["results"]


def test_a_gz_json_is_the_same_document_compressed_and_is_read_back(tmp_path):
    import gzip

    from agents.benchmark.results_file import read_results

    plain = _run(tmp_path, "--executor", "serial", name="plain")
    out = tmp_path / "doc.json.gz"
    assert benchmark.main([*POLICIES, *TINY, "--executor", "serial", "--json", str(out)]) == 0
    doc = json.loads(gzip.decompress(out.read_bytes()))
    assert doc["results"] == plain["results"]
    assert read_results(out) == plain["results"]
    (tmp_path / "bad.json.gz").write_bytes(b"not gzip")
    with pytest.raises(ValueError, match="bad.json.gz: not a gzip-compressed benchmark --json"):
        read_results(tmp_path / "bad.json.gz")


@pytest.mark.slow
def test_ray_gives_the_serial_results(tmp_path):
    pytest.importorskip("ray", reason="ray not installed (pip install 'deploy-env[ray]')")
    serial = _run(tmp_path, "--executor", "serial", *EXECUTOR_ARGS, name="serial")
    onray = _run(tmp_path, "--ray", "local", "--workers", "2", *EXECUTOR_ARGS, name="ray")
    assert onray["meta"]["executor"] == "ray" and onray["meta"]["units"] > 4
    assert serial["results"] == onray["results"]


class _StubLearned:
    """A 'trained model': FixedGamma behind the LearnedPolicy interface."""

    observation_shape = (13,)

    def __init__(self, gamma):
        self.inner = FixedGamma(gamma)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.inner.predict(observation, state, episode_start, deterministic)


@pytest.mark.slow
def test_learned_policy_over_seeds(tmp_path, monkeypatch):
    from agents.policies import learned

    for k in (0, 1):
        (tmp_path / "runs" / f"seed{k}").mkdir(parents=True)

    def fake_load(run_dir, algo=None, env_kwargs=None):
        return _StubLearned(60.0 if str(run_dir).endswith("seed0") else 90.0)

    monkeypatch.setattr(learned, "load_policy", fake_load)
    out = tmp_path / "l.json"
    pattern = str(tmp_path / "runs" / "seed*")
    rc = benchmark.main(
        ["--policies", "fixed:60,120", f"ppo:{pattern}", *TINY, "--json", str(out)]
        + ["--executor", "serial", "--bootstrap-reps", "200", "--markdown", str(tmp_path / "t.md")]
    )
    assert rc == 0
    res = json.loads(out.read_text())["results"]
    p = res["policies"][3]
    assert p["kind"] == "learned" and len(p["runs"]) == 2 and p["observation"] == "sensors"
    scen = scenarios.load_scenarios("sidewind-sweep")[:3]
    assert res["episodes"][p["label"]] == [
        evaluate(FixedGamma(60), scen),
        evaluate(FixedGamma(90), scen),
    ]
    seeds = p["over_seeds"]
    assert seeds["runs"] == 2 and seeds["tasks"] == 3
    allret = [r["return"] for run in res["episodes"][p["label"]] for r in run]
    assert seeds["return_mean"]["value"] == pytest.approx(np.mean(allret))
    lo, hi = seeds["return_iqm"]["ci"]
    assert lo <= seeds["return_iqm"]["value"] <= hi
    assert p["paired"]["over"] == "best-constant"
    assert len(p["per_run"]) == 2
    row = [r for r in (tmp_path / "t.md").read_text().splitlines() if r.startswith("| `ppo:")][0]
    cells = row.split(" | ")[1:]
    assert cells[0] == "2" and sum(c.endswith("*") for c in cells) == 3  # over the seeds
    assert cells[-2] in ("wins", "loses", "no difference")  # then the Δ success


# ------------------------------------------------------------------------------ bad input
@pytest.fixture
def no_work(monkeypatch):
    def fail(*a, **k):
        raise AssertionError("work started despite bad input")

    monkeypatch.setattr(cli, "execute", fail)
    monkeypatch.setattr(executors, "run_unit", fail)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--policies", "greedy:3"], "unknown policy spec 'greedy:3'"),
        (["--policies", "fixed:abc"], "gamma_deg must be a number"),
        (["--policies", "fixed:500"], r"\[0, 180\]"),
        (["--policies", "fixed"], "give the gammas"),
        (["--policies", "oracle:0"], "oracle step"),
        (["--policies", "fixed:30", "fixed:30"], "listed twice"),
        (["--policies", "ppo:/nonexistent/run"], "run directory '/nonexistent/run' not found"),
        (["--policies", "ppo:/nonexistent/seed*"], "no run directory matches"),
        (["--policies", "fixed:0", "--scenarios", "nope-v0"], "unknown scenario set 'nope-v0'"),
        (["--policies", "fixed:0", "--scenarios", "x/missing.csv"], "not found"),
        (["--policies", "fixed:0", "--episodes", "0"], r"--episodes must be in \[1, 41\]"),
        (["--policies", "fixed:0", "--episodes", "42"], r"--episodes must be in \[1, 41\]"),
        (["--policies", "fixed:0", "--env-kwargs", "{bad"], "not valid JSON"),
        (["--policies", "fixed:0", "--env-kwargs", '{"deadline": -1}'], "deadline"),
        (["--policies", "fixed:0", "--json", "/proc/benchmark/out.json"], "--json"),
    ],
)
def test_bad_input_refused_before_work(tmp_path, capsys, no_work, args, message):
    argv = ["--scenarios", "sidewind-sweep", "--json", str(tmp_path / "o.json")] + args
    assert benchmark.main(argv) == 2
    err = capsys.readouterr().err
    assert "error:" in err
    import re

    assert re.search(message, err), err
    assert not (tmp_path / "o.json").exists()


def test_bad_outputs_and_models(tmp_path, capsys, no_work):
    base = ["--policies", "fixed:0", "--scenarios", "sidewind-sweep"]
    afile = tmp_path / "file.txt"
    afile.write_text("x")
    cases = [
        (["--json", str(afile / "out.json")], "not a directory"),
        (["--json", str(tmp_path)], "is a directory"),
        (
            ["--json", str(tmp_path / "a.json"), "--csv", str(tmp_path / "a.json")],
            "is also the output --json",
        ),
        (["--json", str(tmp_path / "a.json"), "--plots", str(afile)], "--plots"),
        (["--json", str(tmp_path / "a.json"), "--readme", str(afile)], "no <!-- benchmark:start"),
    ]
    empty_run = tmp_path / "run0"
    empty_run.mkdir()
    cases.append(
        (
            ["--json", str(tmp_path / "a.json"), "--policies", f"ppo:{empty_run}"],
            "model file .*model.zip not found",
        )
    )
    import re

    for extra, message in cases:
        assert benchmark.main(base + extra) == 2, extra
        err = capsys.readouterr().err
        assert re.search(message, err), (extra, err)
    assert afile.read_text() == "x"


def test_partial_run_keeps_the_finished_result(tmp_path, monkeypatch):
    out = tmp_path / "out.json"
    out.write_text('{"finished": true}\n')

    def crash(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "execute", crash)
    rc = benchmark.main(["--policies", "fixed:0", *TINY, "--json", str(out)])
    assert rc == 130
    assert out.read_text() == '{"finished": true}\n'
    assert sorted(os.listdir(tmp_path)) == ["out.json"]


def test_units_and_shards_do_not_change_results():
    scen = scenarios.load_scenarios("random-v2")[:5]
    specs = benchmark.parse_policies(["fixed:45", "oracle"], oracle_step=60)
    a = benchmark.make_units(specs, scen, {}, shard_episodes=1, slots=1)
    b = benchmark.make_units(specs, scen, {}, shard_episodes=1000, slots=64)
    assert len(a) == 10 and len(b) == 2
    ra = benchmark.collect(specs, a, benchmark.execute(a, "serial", progress=False))
    rb = benchmark.collect(specs, b, benchmark.execute(b, "serial", progress=False))
    assert ra == rb


@pytest.mark.slow
def test_evaluate_gives_the_same_records_on_the_parallel_kernel():
    scen = scenarios.load_scenarios("strong-v2")[:70]
    serial = evaluate(FixedGamma(45), scen, slots=64)
    parallel = evaluate(FixedGamma(45), scen, slots=64, parallel=True)
    assert parallel == serial
    assert 0 < sum(r["success"] for r in serial) < len(scen)  # both outcomes occur


def test_readme_block():
    text = f"a\n{benchmark.README_START}\nold\n{benchmark.README_END}\nb\n"
    assert benchmark.update_readme(text, "T\n") == (
        f"a\n{benchmark.README_START}\nT\n{benchmark.README_END}\nb\n"
    )
    with pytest.raises(benchmark.BenchmarkError):
        benchmark.update_readme("no markers", "T\n")
    once = benchmark.update_readme("a\n<!-- RESULTS -->\nb\n", "T\n")
    assert once == f"a\n{benchmark.README_START}\nT\n{benchmark.README_END}\nb\n"
    assert benchmark.update_readme(once, "U\n") == once.replace("T\n", "U\n")


def test_path_type_accepted():
    assert scenarios.load_scenarios(Path(scenarios.shipped_path("sidewind-sweep")))[0]["seed"] == (
        scenarios.seed_base("sidewind-sweep")
    )


@pytest.mark.slow
def test_a_new_policy_kind_is_one_class(tmp_path, monkeypatch):
    from agents.benchmark.specs import KINDS, PolicyKind, PolicySpec

    class Late(PolicyKind):
        """Release at 100 deg: one class, nothing else touched."""

        name = "late"
        prefixes = ("late",)

        def parse(self, prefix, arg, token, options):
            return [PolicySpec("late", self.name, {"gamma": 100.0})]

        def run(self, worker, scenarios, env_kwargs, slots):
            return evaluate(FixedGamma(worker["gamma"]), scenarios, env_kwargs, slots=slots)

    monkeypatch.setitem(KINDS, "late", Late())
    out = tmp_path / "k.json"
    argv = ["--policies", "late", "fixed:100", *TINY, "--json", str(out), "--executor", "serial"]
    assert benchmark.main([*argv, "--bootstrap-reps", "100"]) == 0
    res = json.loads(out.read_text())["results"]
    assert [p["label"] for p in res["policies"]] == ["best-constant", "late", "fixed:100"]
    assert res["episodes"]["late"] == res["episodes"]["fixed:100"]
    assert benchmark.EPISODE_COLUMNS is EPISODE_KEYS  # one list
    assert list(res["episodes"]["late"][0][0]) == [
        k for k in benchmark.EPISODE_COLUMNS if k != "gamma"
    ]


def test_episode_records_keep_every_final_info_key_of_the_env():
    from agents.evaluation import FINAL_KEYS
    from deploy_env.envs.wing_deploy import WingDeployEnv

    env = WingDeployEnv()
    env.reset(seed=0)
    done, info = False, {}
    while not done:
        _, _, terminated, truncated, info = env.step(1)
        done = terminated or truncated
    final = set(info) - {"scenario"} - set(env.reset(seed=0)[1])
    assert set(FINAL_KEYS) | {"release_deg"} == final
    rec = evaluate(FixedGamma(60), scenarios.load_scenarios("random-v2")[:1])[0]
    assert list(rec) == [k for k in EPISODE_KEYS if k != "gamma"]


def test_best_constant_is_cached_for_the_same_validation_env_and_code(tmp_path, monkeypatch):
    """A second run on the same validation scenarios, environment arguments and code reads the
    best constant from the cache (no validation deployment run), --no-cache recomputes it, and
    other validation scenarios or another code version miss."""
    from agents.benchmark import constant_cache

    first = _run(tmp_path, name="first")
    second = _run(tmp_path, name="second")
    fresh = _run(tmp_path, "--no-cache", name="fresh")
    assert first["meta"]["best_constant_cache"]["status"] == "stored"
    assert second["meta"]["best_constant_cache"]["status"] == "hit"
    assert fresh["meta"]["best_constant_cache"] == {"status": "off"}
    for doc in (second, fresh):
        assert doc["results"]["reference"] == first["results"]["reference"]
        assert doc["results"]["policies"] == first["results"]["policies"]
    validation = 4 * 121  # --validation-episodes 4, the 1-deg grid
    assert first["meta"]["episodes_run"] - second["meta"]["episodes_run"] == validation
    other = _run(tmp_path, "--validation-episodes", "5", name="other")
    assert other["meta"]["best_constant_cache"]["status"] == "stored"
    monkeypatch.setattr(constant_cache, "source_digest", lambda: "another code version")
    assert _run(tmp_path, name="code")["meta"]["best_constant_cache"]["status"] == "stored"
    # a corrupt cache file is ignored and replaced
    for path in constant_cache.cache_dir().iterdir():
        path.write_text("{not json")
    assert _run(tmp_path, name="corrupt")["meta"]["best_constant_cache"]["status"] == "stored"
