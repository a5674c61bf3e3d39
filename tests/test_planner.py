"""The clairvoyant planner: branches are exact copies, its plan replays in the env to the same
return, and it is never worse than the fixed gammas it starts from."""

from __future__ import annotations

import numpy as np
import pytest

from agents.evaluation import evaluate, scenario_options
from agents.policies.fixed_gamma import FixedGamma
from agents.policies.search.planner import NEVER, ClairvoyantPlanner
from deploy_env.envs.batch import DeploymentBatch, make_config, validate_options
from deploy_env.envs.wing_deploy import WingDeployEnv

SCENARIOS = [
    {"seed": 3_000_000_001, "wind": [8.0, -19.0, 0.0]},  # strong sidewind: a wing lags
    {"seed": 3_000_000_002, "wind": [14.0, -9.0, 0.0]},
    {
        "seed": 3_000_000_003,
        "wind": [-5.0, 12.0, 0.0],
        "gust": {"peak": [0.0, 6.0, 0.0], "start": 5.0, "half_length": 10.0},
        "turbulence": {"w20": 10.0, "altitude": 50.0},
    },
]


@pytest.mark.parametrize("observation", ["sensors", "avionics"])
def test_copy_slot_gives_the_same_data_bit_for_bit(observation):
    cfg = make_config(observation=observation)  # avionics: the sensor noise is copied too
    batch = DeploymentBatch(cfg, 3)
    s = SCENARIOS[2]
    batch.reset_one(0, np.random.default_rng(s["seed"]), validate_options(scenario_options(s), cfg))
    rng = np.random.default_rng(0)
    live = np.array([True, False, False])
    for _ in range(20):
        batch.step(rng.integers(0, 2, 3), live)
    batch.copy_slot(0, np.array([1, 2]))
    live[:] = True
    for _ in range(60):
        a = np.full(3, int(rng.integers(0, 2)))
        obs, r, term, _, _ = batch.step(a, live)
        assert np.array_equal(obs[0], obs[1]) and np.array_equal(obs[0], obs[2])
        assert r[0] == r[1] == r[2]
        live &= ~term
    for name in DeploymentBatch.SLOT_ARRAYS:
        a = getattr(batch, name)
        assert np.array_equal(a[0], a[1]) and np.array_equal(a[0], a[2]), name


@pytest.mark.parametrize("observation", ["sensors", "avionics"])
def test_slot_arrays_cover_every_per_deployment_array(observation):
    batch = DeploymentBatch(make_config(observation=observation), 5)
    per_slot = {
        k
        for k, v in vars(batch).items()
        if isinstance(v, np.ndarray)
        and v.ndim >= 1
        and v.shape[0] == 5
        and k not in ("_out", "_obs")
    }
    assert per_slot == set(DeploymentBatch.SLOT_ARRAYS)


def _replay(scenario, actions):
    env = WingDeployEnv()
    env.reset(seed=scenario["seed"], options=scenario_options(scenario))
    total, info = 0.0, {}
    for a in actions:
        _, r, term, trunc, info = env.step(int(a))
        total += r
        if term or trunc:
            break
    return total, info


@pytest.mark.slow
@pytest.mark.parametrize("k", range(len(SCENARIOS)))
def test_plan_replays_and_beats_its_fixed_gammas(k):
    s = SCENARIOS[k]
    gammas = (0.0, 40.0, 80.0, 120.0, NEVER)
    planner = ClairvoyantPlanner(gammas=gammas, every=8)
    rec = planner.plan(s, extra_gammas=[97.0])
    total, info = _replay(s, rec["actions"])
    assert total == rec["return"]  # the plan is a real episode, bit for bit
    assert info["success"] == rec["success"] and info["t_B"] == rec["t_B"]
    for g in (0.0, 40.0, 80.0, 97.0, 120.0):
        (fg,) = evaluate(FixedGamma(g), [s])
        assert rec["return"] >= fg["return"], (g, rec["return"], fg["return"])


class RollGuard:
    """A memoryless closed-loop rule that is no gamma rule: engaged while the roll stays under
    0.12 pi and the mean hinge angle under 0.8 of the lock angle (sensors rows 7 and 0-1)."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        o = np.atleast_2d(observation)
        a = (np.abs(o[:, 7]) < 0.12) & (o[:, :2].mean(axis=1) < 0.8)
        return a.astype(np.int64), None


@pytest.mark.parametrize("k", [1, 2])
def test_plan_with_a_base_policy_replays_and_beats_it(k):
    """One decision at launch (every = 1000) between "released from now on" and the base
    policy: the plan follows the base between decisions, replays bit for bit, and is at least
    the base's return, which the gamma rule alone does not reach on these scenarios."""
    s = SCENARIOS[k]
    planner = ClairvoyantPlanner(gammas=(0.0,), base_policies=[RollGuard()], every=1000)
    rec = planner.plan(s)
    total, info = _replay(s, rec["actions"])
    assert total == rec["return"] and info["success"] == rec["success"]
    (base,) = evaluate(RollGuard(), [s])
    alone = ClairvoyantPlanner(gammas=(0.0,), every=1000).plan(s)
    assert rec["return"] >= base["return"] > alone["return"], (rec, base, alone)


def test_planner_refuses_bad_arguments():
    with pytest.raises(ValueError, match="every"):
        ClairvoyantPlanner(every=0)
    with pytest.raises(ValueError, match="gamma"):
        ClairvoyantPlanner(gammas=(-5.0,))
    with pytest.raises(ValueError, match="horizon_s"):
        ClairvoyantPlanner(horizon_s=-1.0)
    with pytest.raises(ValueError, match="seed"):
        ClairvoyantPlanner().plan({"wind": [0.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match=r"base_policies\[0\] has no predict"):
        ClairvoyantPlanner(base_policies=[object()])
    recurrent = RollGuard()
    recurrent.recurrent = True
    with pytest.raises(ValueError, match=r"base_policies\[0\] is recurrent"):
        ClairvoyantPlanner(base_policies=[recurrent])


@pytest.mark.slow
def test_headroom_command_end_to_end(tmp_path, capsys):
    """The headroom command on a few scenarios: its rows, and the planner at least the oracle
    and the oracle at least the best constant on every scenario they share."""
    import json

    from agents.benchmark import headroom

    out = tmp_path / "h.json"
    rc = headroom.main(
        ["--variants", "strong", "--episodes", "4", "--validation-episodes", "3",
         "--plan-episodes", "2", "--plan-every", "20", "--plan-oracle-failures", "--json", str(out),
         "--markdown", str(tmp_path / "h.md")]
    )  # fmt: skip
    assert rc == 0
    data = json.loads(out.read_text())
    (v,) = data["variants"]
    assert v["variant"] == "deploy_env/WingDeployStrong-v2" and v["test_set"] == "strong-v2"
    const, oracle = v["rows"][:2]
    assert const["episodes"] == oracle["episodes"] == 4
    assert oracle["delta_return"] >= 0.0 and oracle["mean_return"] >= const["mean_return"]
    c2, o2, plan = v["planner_rows"]
    assert plan["episodes"] == 2 and plan["mean_return"] >= o2["mean_return"]
    assert "clairvoyant planner" in (tmp_path / "h.md").read_text()
    f = v["planner_on_oracle_failures"]
    lost = round((1.0 - oracle["success_rate"]) * 4)
    assert f["oracle_failures"] == lost and 0 <= f["planner_saved"] <= lost
    assert f["ceiling_success_rate"] == (4 - lost + f["planner_saved"]) / 4
    assert "best constant" in capsys.readouterr().out


@pytest.mark.slow
def test_headroom_plan_bases(tmp_path, monkeypatch, capsys):
    """``--plan-bases``: every training seed of a learned token becomes a base policy of the
    planner (on the oracle's failures here); anything but a learned model is refused."""
    import json

    from agents.benchmark import headroom
    from agents.policies import learned

    for k in (0, 1):
        (tmp_path / "runs" / f"seed{k}").mkdir(parents=True)
    loaded = []

    def fake_load(run_dir, algo=None, env_kwargs=None):
        loaded.append((str(run_dir), algo))
        return RollGuard()

    monkeypatch.setattr(learned, "load_policy", fake_load)
    out = tmp_path / "h.json"
    rc = headroom.main(
        ["--variants", "strong", "--episodes", "3", "--validation-episodes", "2",
         "--plan-episodes", "0", "--plan-every", "40", "--plan-oracle-failures",
         "--plan-bases", f"ppo:{tmp_path / 'runs' / 'seed*'}", "--json", str(out)]
    )  # fmt: skip
    assert rc == 0 and [a for _, a in loaded] == ["ppo", "ppo"]
    (v,) = json.loads(out.read_text())["variants"]
    f = v["planner_on_oracle_failures"]
    assert f["plan_bases"] == 2 and len(f["saved_scenarios"]) == f["planner_saved"]
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        headroom.main(["--plan-bases", "fixed:60"])
    assert e.value.code == 2 and "--plan-bases: 'fixed:60' is not a learned model" in (
        capsys.readouterr().err
    )


def test_release_kind_runs_a_policy_file(tmp_path):
    """``release:FILE`` in the benchmark's registry: a constant-choice option file behaves as
    FixedGamma of its angle."""
    from agents.benchmark.specs import parse_policies
    from agents.policies.release_option import ConstantChooser, ReleaseOption

    grid = np.arange(1.0, 121.0)
    path = tmp_path / "seed0.json"
    ReleaseOption(ConstantChooser(69), grid, k=2).save(path)  # grid[69] = 70 deg
    (spec,) = parse_policies([f"release:{path}"])
    (worker,) = spec.worker_specs()
    recs = spec.impl.run(worker, SCENARIOS[:2], {}, 8)
    ref = evaluate(FixedGamma(70.0), SCENARIOS[:2])
    assert [r["return"] for r in recs] == [r["return"] for r in ref]
    # a worker loads the file once for all its shards, and each shard starts afresh
    calls = []
    load = ReleaseOption.load
    try:
        ReleaseOption.load = classmethod(lambda cls, p: calls.append(p) or load(p))
        path2 = tmp_path / "seed1.json"
        ReleaseOption(ConstantChooser(69), grid, k=2).save(path2)
        (worker2,) = parse_policies([f"release:{path2}"])[0].worker_specs()
        shards = [spec.impl.run(worker2, SCENARIOS[k : k + 1], {}, 8) for k in (0, 1, 0)]
    finally:
        ReleaseOption.load = load
    assert calls == [str(path2)]
    assert [r[0]["return"] for r in shards] == [
        ref[0]["return"],
        ref[1]["return"],
        ref[0]["return"],
    ]
