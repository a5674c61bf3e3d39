"""The release-option policy, its one-decision environment and a tiny training run."""

import tempfile

import numpy as np
import pytest

from agents import FixedGamma
from agents.evaluation import evaluate
from agents.policies.release_option import ConstantChooser, MLPChooser, ReleaseOption
from agents.scenarios import STRONG_WIND
from agents.training.release_option.data import (
    FULL_GRID_DEG,
    GRID_DEG,
    early_observations,
    sampled,
    sweep,
)
from agents.training.release_option.env import ReleaseDecisionEnv
from agents.training.release_option.train import paired_bootstrap, train_one, val_score

GRID = np.array([10.0, 20.0, 105.0])


def obs_row(mean_deg, t, n_obs=13):
    o = np.zeros(n_obs, dtype=np.float32)
    o[0] = o[1] = mean_deg / 120.0
    o[12] = t
    return o


class Recorder:
    """A chooser that records what it was shown and picks index 1 (20 deg)."""

    def __init__(self):
        self.seen = []

    def __call__(self, feats):
        self.seen.append(np.array(feats))
        return np.ones(len(feats), dtype=np.int64)


def test_latch_single_observation():
    rec = Recorder()
    pol = ReleaseOption(rec, GRID, k=2)
    angles = [0.0, 25.0, 30.0, 15.0, 25.0, 5.0]  # above gamma before the decision step
    acts, state = [], None
    for j, a in enumerate(angles):
        act, state = pol.predict(
            obs_row(a, j * 0.01), state=state, episode_start=np.array([j == 0])
        )
        acts.append(int(act))
    # engaged through step 1 although the angle passed 20 deg; released at step 2; latched
    assert acts == [1, 1, 0, 0, 0, 0]
    assert len(rec.seen) == 1 and rec.seen[0].shape == (1, 13)
    assert rec.seen[0][0, 0] == pytest.approx(30.0 / 120.0)  # the observation of step k = 2
    # a new episode (episode_start) resets the latch and the choice
    act, state = pol.predict(obs_row(0.0, 0.0), state=state, episode_start=np.array([True]))
    assert int(act) == 1 and np.isnan(state[0, 1])


def test_vector_observations_and_feature_steps():
    rec = Recorder()
    pol = ReleaseOption(rec, GRID, k=2, feature_steps=(1, 2))
    seq = [[0.0, 0.0], [1.0, 2.0], [3.0, 30.0], [25.0, 31.0], [10.0, 5.0]]
    out, state = [], None
    for j, (a, b) in enumerate(seq):
        obs = np.stack([obs_row(a, j * 0.01), obs_row(b, j * 0.01)])
        act, state = pol.predict(obs, state=state, episode_start=np.full(2, j == 0))
        out.append(act.tolist())
    # env 0 reaches 20 deg at step 3, env 1 is past it at the decision step 2
    assert out == [[1, 1], [1, 1], [1, 0], [0, 0], [0, 0]]
    assert rec.seen[0].shape == (2, 26)
    np.testing.assert_allclose(rec.seen[0][:, 0] * 120, [1.0, 2.0], rtol=1e-6)  # step 1
    np.testing.assert_allclose(rec.seen[0][:, 13] * 120, [3.0, 30.0], rtol=1e-6)  # step 2
    with pytest.raises(ValueError, match="feature_steps"):
        ReleaseOption(rec, GRID, k=2, feature_steps=(3,))
    with pytest.raises(ValueError, match="k must"):
        ReleaseOption(rec, GRID, k=-1)


@pytest.fixture(scope="module")
def scenarios():
    return sampled(STRONG_WIND, 123_000, 6)


def test_constant_option_is_fixed_gamma(scenarios, tmp_path):
    """With the wings below the smallest choice at step k, option(g) = FixedGamma(g)."""
    ours = evaluate(ReleaseOption(ConstantChooser(2), GRID, k=2), scenarios)
    ref = evaluate(FixedGamma(105.0), scenarios)
    assert [r["return"] for r in ours] == [r["return"] for r in ref]
    pol = ReleaseOption(MLPChooser([(np.zeros((13, 3)), np.array([0.0, 1.0, 0.0]))], 0, 1), GRID)
    pol.save(tmp_path / "p.json")
    again = ReleaseOption.load(tmp_path / "p.json")
    a = evaluate(again, scenarios)
    b = evaluate(FixedGamma(20.0), scenarios)
    assert [r["return"] for r in a] == [r["return"] for r in b]


def test_decision_env_seeded_deterministic_and_table(scenarios, tmp_path):
    envs = [ReleaseDecisionEnv(scenarios, GRID, k=2) for _ in range(2)]
    o1, i1 = envs[0].reset(seed=7)
    o2, i2 = envs[1].reset(seed=7)
    assert i1["item"] == i2["item"] and np.array_equal(o1, o2)
    _, r1, term, trunc, info = envs[0].step(2)
    _, r2, _, _, _ = envs[1].step(2)
    assert term and not trunc and r1 == r2
    s = scenarios[i1["item"]]
    ref = evaluate(FixedGamma(105.0), [s])[0]
    assert r1 == pytest.approx(ref["return"], abs=1e-9) and info["success"] == ref["success"]
    # the memo (a cached sweep) gives the simulated outcomes
    data = sweep(scenarios, GRID, name="t", cache_dir=tmp_path, verbose=False)
    feats = data["obs"][:, 2]
    np.testing.assert_array_equal(feats, early_observations(scenarios, kmax=2)[:, 2])
    memo = ReleaseDecisionEnv(scenarios, GRID, k=2, table=data["returns"], features=feats)
    for seed in (1, 2, 3):
        for a in range(3):
            ob_sim, info_sim = envs[0].reset(seed=seed)
            ob_tab, info_tab = memo.reset(seed=seed)
            assert info_sim["item"] == info_tab["item"]
            np.testing.assert_array_equal(ob_sim, ob_tab)
            assert envs[0].step(a)[1] == pytest.approx(memo.step(a)[1], abs=1e-9)
    with pytest.raises(ValueError, match="action"):
        memo.reset(seed=0)
        memo.step(3)


def _synthetic(n, rng):
    """Best arm 20 deg where x0 > 1 (a rare corner), else 105 deg; 10 deg never best."""
    X = rng.normal(size=(n, 13))
    corner = X[:, 0] > 1.0
    R = np.full((n, GRID_DEG.size), -10.0)
    R[:, GRID_DEG == 105.0] = np.where(corner, -15.0, 5.0)[:, None]
    R[:, GRID_DEG == 20.0] = np.where(corner, 4.0, -1.0)[:, None]
    full = {"grid": GRID_DEG, "success": R > 0}
    return {"X": X, "R": R, "full": full, "corner": corner, "scenarios": list(range(n))}


@pytest.mark.slow
@pytest.mark.parametrize("method", ["bc+pg", "bc+ppo"])
def test_tiny_training_run_finds_the_corner(method, tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # SB3's default logger's home
    rng = np.random.default_rng(0)
    train, val = _synthetic(400, rng), _synthetic(200, rng)
    const = max(val["R"][:, j].mean() for j in range(GRID_DEG.size))
    res = train_one(train, val, seed=0, method=method, bc_epochs=30, pg_epochs=20,
                    ppo_steps=2048, log=lambda *_: None)  # fmt: skip
    ret, succ = val_score(res["chooser"], val)
    assert ret > const + 1.0 and succ > 0.95
    assert res["selected"]["val_return"] == pytest.approx(ret)
    assert list(tmp_path.glob("SB3-*")) == []  # no empty tempdir/SB3-<date> left behind


def test_paired_bootstrap():
    d = np.r_[np.zeros(90), np.ones(10)]
    lo, hi = paired_bootstrap(d)
    assert lo < 0.1 < hi and lo > 0.0
    assert paired_bootstrap(np.full(50, 2.0)) == (2.0, 2.0)
    assert set(FULL_GRID_DEG) >= set(GRID_DEG)


def test_option_table_needs_the_wings_below_the_smallest_choice():
    from agents.training.release_option.train import option_table

    obs = np.zeros((2, 7, 13))
    obs[:, 5, :2] = 0.5 / 120.0
    obs[:, 6, :2] = 1.5 / 120.0
    data = {"grid": FULL_GRID_DEG, "returns": np.arange(242.0).reshape(2, 121), "obs": obs}
    np.testing.assert_array_equal(option_table(data, 5), data["returns"][:, 1:])
    with pytest.raises(ValueError, match="k = 6"):
        option_table(data, 6)


def test_model_fingerprint_tells_models_apart():
    from agents.training.release_option.data import model_fingerprint

    assert model_fingerprint() == model_fingerprint({})
    assert model_fingerprint() != model_fingerprint({"roll_limit_deg": 80.0})


@pytest.mark.parametrize("observation", ["privileged", "avionics"])
def test_sweep_returns_do_not_depend_on_the_observation_set(observation):
    """The pools' sweeps are run once, with the sensors set, and reused for the others (only
    the early observations are taken again): the observation set changes neither the dynamics
    nor the reward, so FixedGamma's episodes are the same, here in strong winds."""
    scen = sampled(STRONG_WIND, 123_000_000, 6)
    for g in (0.0, 15.0, 70.0, 120.0):
        a = evaluate(FixedGamma(g), scen)
        b = evaluate(FixedGamma(g), scen, {"observation": observation})
        assert [r["return"] for r in a] == [r["return"] for r in b]
        assert [r["failure"] for r in a] == [r["failure"] for r in b]
