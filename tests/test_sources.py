"""The wind corners (agents/scenarios/corners.py, one declaration for every user) and the
training-scenario sources."""

from __future__ import annotations

import numpy as np
import pytest

from agents.scenarios.corners import CORNER, STRONG_CORNER, WindCorner
from agents.scenarios.seeds import EPISODE_STREAMS
from agents.training.sources import SOURCES, CornerMixture, FailureReplay, FixedPool
from deploy_env.envs.batch import make_config
from deploy_env.envs.sb3 import WingDeploySB3VecEnv
from deploy_env.envs.sources import DISTRIBUTION, ScenarioSource
from deploy_env.streams import EpisodeStreams
from deploy_env.wind.distribution import WindDistribution


# ---- the corners ------------------------------------------------------------------------------
def test_each_user_of_a_corner_gets_the_winds_it_had():
    from agents.training import distill
    from agents.training.release_option import data as release_option_data

    # the distillation pool's corner part: one side of CORNER, as it was written out
    assert distill.CORNER_WINDS == WindDistribution(backwind=(0.0, 15.0), sidewind=(16.5, 18.0))
    # the release option's two sides of STRONG_CORNER
    assert release_option_data.CORNER_POS == WindDistribution(
        backwind=(0.0, 18.0), sidewind=(17.0, 25.0)
    )
    assert release_option_data.CORNER_NEG == WindDistribution(
        backwind=(0.0, 18.0), sidewind=(-25.0, -17.0)
    )
    winds = [[0.0, 17.0, 0.0], [-0.1, 20.0, 0.0], [5.0, -16.9, 0.0], [18.0, -25.0, 1.0]]
    scen = [{"wind": w} for w in winds]
    np.testing.assert_array_equal(release_option_data.is_corner(scen), [True, False, False, True])
    assert CORNER.backwind == (0.0, 15.0) and CORNER.sidewind == (16.5, 18.0)
    assert STRONG_CORNER.backwind == (0.0, 18.0) and STRONG_CORNER.sidewind == (17.0, 25.0)


def test_a_corner_redraw_is_the_experiments_draw():
    """backwind, then the side, then the magnitude, from the one generator."""
    for k in range(20):
        g, ref = np.random.default_rng(k), np.random.default_rng(k)
        w = CORNER.redraw([1.0, 2.0, 3.0], g)
        b = ref.uniform(0.0, 15.0)
        s = (1.0 if ref.random() >= 0.5 else -1.0) * ref.uniform(16.5, 18.0)
        np.testing.assert_array_equal(w, [b, s, 3.0])


def test_a_corner_outside_the_wind_bounds_is_refused():
    with pytest.raises(ValueError, match="magnitude range"):
        WindCorner(backwind=(0.0, 15.0), sidewind=(-1.0, 18.0))
    with pytest.raises(ValueError, match="sidewind"):
        WindCorner(backwind=(0.0, 15.0), sidewind=(16.5, 1e6))
    with pytest.raises(ValueError, match="backwind"):
        WindCorner(backwind=(15.0, 0.0), sidewind=(16.5, 18.0))


# ---- the training-scenario sources ---------------------------------------------------------------
CFG = make_config()
GUSTY = make_config(wind={"gust": True, "turbulence": True})


def episodes(source, n, cfg=CFG, start=0):
    return [source.episode(0, np.random.default_rng(start + k), cfg)[1] for k in range(n)]


def test_every_source_has_its_declared_stream():
    streams = {}
    for name, src in SOURCES.items():
        assert src.name == name
        if src.stream is not None:
            assert EPISODE_STREAMS[name] == src.stream
            streams[src.stream] = name
    assert set(streams.values()) == set(EPISODE_STREAMS) and DISTRIBUTION.stream is None


def test_the_default_source_draws_what_the_distribution_draws():
    for k in range(20):
        streams, scen = DISTRIBUTION.episode(3, np.random.default_rng(k), GUSTY)
        assert streams.entropy == EpisodeStreams(np.random.default_rng(k)).entropy
        plain = GUSTY.wind.sample(np.random.default_rng(k))
        np.testing.assert_array_equal(scen["wind"], plain["wind"])
        np.testing.assert_array_equal(scen["gust"]["peak"], plain["gust"]["peak"])
        assert scen["turbulence"] == plain["turbulence"]
    with pytest.raises(ValueError, match="source must be None or a"):
        WingDeploySB3VecEnv(num_envs=1, source="corner")


def test_corner_weight_backwind_and_sidewind_ranges():
    src = CornerMixture(0.3, WindCorner((0.0, 15.0), (16.5, 18.0)))
    winds = np.array([d["wind"] for d in episodes(src, 4000)])
    plain = np.array([d["wind"] for d in episodes(DISTRIBUTION, 4000)])
    moved = np.any(winds != plain, axis=1)
    # the redrawn ones lie in the corner, on both sides; the others are the plain draws
    assert np.all((winds[moved, 0] >= 0.0) & (winds[moved, 0] <= 15.0))
    assert np.all((np.abs(winds[moved, 1]) >= 16.5) & (np.abs(winds[moved, 1]) <= 18.0))
    assert 0.4 < np.mean(winds[moved, 1] > 0) < 0.6
    np.testing.assert_array_equal(winds[moved, 2], plain[moved, 2])
    p = moved.mean()
    assert abs(p - 0.3) < 4 * np.sqrt(0.3 * 0.7 / 4000), p
    again = np.array([d["wind"] for d in episodes(src, 4000)])  # reproducible
    np.testing.assert_array_equal(again, winds)


def test_corner_weight_zero_is_the_plain_draws_and_the_redraw_leaves_gust_and_turbulence():
    for weight in (0.0, 1.0):
        src = CornerMixture(weight)
        for a, b in zip(episodes(src, 50, GUSTY), episodes(DISTRIBUTION, 50, GUSTY), strict=True):
            if weight == 0.0:
                np.testing.assert_array_equal(a["wind"], b["wind"])
            else:
                assert abs(a["wind"][1]) >= 16.5
            np.testing.assert_array_equal(a["gust"]["peak"], b["gust"]["peak"])
            assert a["turbulence"] == b["turbulence"]


def test_fifo_buffer_and_replay_fraction():
    replay = FailureReplay(fraction=0.25, size=3)
    for slot, entropy in enumerate((11, 12, 13, 14)):
        replay.entropy[slot], replay.replayed[slot] = entropy, False
        replay.episode_end(slot, success=False)
    assert list(replay.buffer) == [12, 13, 14]  # the oldest left first
    replay.entropy[9], replay.replayed[9] = 12, True
    replay.episode_end(9, success=False)  # a replayed failure stays, now the newest
    assert list(replay.buffer) == [13, 14, 12]
    n = 4000
    picks = [replay.choose(EpisodeStreams(np.random.default_rng(k))) for k in range(n)]
    p = np.mean([r for _, r in picks])
    assert abs(p - 0.25) < 4 * np.sqrt(0.25 * 0.75 / n), p
    assert {e for e, r in picks if r} == {12, 13, 14}
    assert all(e not in (12, 13, 14) for e, r in picks if not r)
    # an empty buffer never replays, whatever the fraction
    empty = FailureReplay(fraction=1.0, size=3)
    assert not any(empty.choose(EpisodeStreams(np.random.default_rng(k)))[1] for k in range(50))
    # a slot this source never started is not recorded
    empty.episode_end(5, success=False)
    assert not empty.buffer


def test_a_replayed_deployment_is_the_failed_one_exactly():
    replay = FailureReplay(fraction=1.0, size=10)
    venv = WingDeploySB3VecEnv(num_envs=2, source=replay, wind={"gust": True, "turbulence": True})
    venv.seed(3)
    venv.reset()
    failed = venv.batch.scenarios[0]
    w_failed = venv.batch.W[0].copy()
    replay.episode_end(0, success=False)  # slot 0's deployment failed: it enters the buffer
    assert list(replay.buffer) == [replay.entropy[0]]
    venv.batch.reset_one(1, venv.rngs[1], {})
    assert replay.replayed[1]
    again = venv.batch.scenarios[1]
    for key in failed:
        a, b = again[key], failed[key]
        for k in a if isinstance(a, dict) else [None]:
            x, y = (a[k], b[k]) if k is not None else (a, b)
            np.testing.assert_array_equal(np.asarray(x), np.asarray(y), err_msg=f"{key} {k}")
    np.testing.assert_array_equal(venv.batch.W[1], w_failed)  # the turbulence samples too
    replay.episode_end(1, success=True)  # it completes when replayed: it leaves the buffer
    assert not replay.buffer and replay.counts["learned"] == 1


def test_a_fixed_pool_episode_is_the_evaluation_of_its_scenario():
    from agents.evaluation import evaluate, scenario_options
    from agents.policies.fixed_gamma import FixedGamma
    from agents.training import distill
    from deploy_env.envs.batch import DeploymentBatch, validate_options

    pool = distill.pool_scenarios(3, 3)
    src = FixedPool(pool)
    venv = WingDeploySB3VecEnv(num_envs=1, source=src, randomize=True)
    venv.seed(0)
    venv.reset()
    seen = set()
    for _ in range(6):
        j = src.current[0]
        seen.add(j)
        (rec,) = evaluate(FixedGamma(60.0), [pool[j]], {"randomize": True})
        ref = DeploymentBatch(venv.config, 1)
        opts = validate_options(scenario_options(pool[j]), venv.config)
        ref.reset_one(0, np.random.default_rng(pool[j]["seed"]), opts)
        for name in ("X", "P", "W", "DT", "VBND"):
            np.testing.assert_array_equal(getattr(venv.batch, name), getattr(ref, name), name)
        assert venv.batch.scenarios[0]["launch_speed"] == ref.scenarios[0]["launch_speed"]
        np.testing.assert_array_equal(venv.batch.scenarios[0]["wind"], pool[j]["wind"])
        ret, done = 0.0, False
        policy = FixedGamma(60.0)
        while not done:
            action, _ = policy.predict(venv.batch.observe())
            _, r, d, _ = venv.step(np.asarray(action).reshape(1))
            ret, done = ret + float(r[0]), bool(d[0])
        assert ret == pytest.approx(rec["return"], rel=1e-6)  # the VecEnv's float32 rewards
    assert len(seen) > 1
    with pytest.raises(ValueError, match="only the winds are pinned"):
        FixedPool([{"seed": 1, "wind": [0, 0, 0], "launch_speed": 30.0}])


# ---- the corner source gives the run the experiment gave when it patched the library (issue 13;
# the replay's and the corner's runs before and after are compared end to end in issue 27's report)
def _patched_corner_sample(weight, corner):
    """experiments/corner_training.py as it was (scripts/ then): a replacement of
    WindDistribution.sample."""
    plain = WindDistribution.sample

    def sample(self, rng):
        streams = rng if isinstance(rng, EpisodeStreams) else EpisodeStreams(rng)
        out = plain(self, streams)
        g = streams.generator(97)
        if g.random() < weight:
            w = np.array(out["wind"], dtype=float)
            w[0] = g.uniform(*corner.backwind)
            w[1] = (1.0 if g.random() >= 0.5 else -1.0) * g.uniform(*corner.sidewind)
            out["wind"] = w
        return out

    return sample


def _run(venv, steps, seed=5):
    rng = np.random.default_rng(seed)
    venv.seed(11)
    out = [venv.reset().copy()]
    for _ in range(steps):
        obs, reward, done, _ = venv.step(rng.integers(0, 2, venv.num_envs))
        out += [obs.copy(), reward.copy(), done.copy()]
    return out


def _same_run(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


def test_the_corner_source_is_the_patched_experiment_bit_for_bit(monkeypatch):
    corner = WindCorner((0.0, 15.0), (16.5, 18.0))
    new = _run(WingDeploySB3VecEnv(num_envs=4, source=CornerMixture(0.5, corner)), 400)
    monkeypatch.setattr(WindDistribution, "sample", _patched_corner_sample(0.5, corner))
    old = _run(WingDeploySB3VecEnv(num_envs=4), 400)
    _same_run(new, old)


# ---- a new source: one subclass, one stream number, one row (EXTENDING_NOTES.md) ---------------
@pytest.mark.slow
def test_a_new_source_is_one_class_a_stream_and_a_row(tmp_path, monkeypatch):
    """A source that halves the sidewind of a random half of the episodes: the class, its
    stream number in EPISODE_STREAMS and its row in SOURCES are all it takes to train on it
    (train.py's main takes it; validation and the held-out scenarios stay the task's)."""
    from agents.training import main as train_main

    class Calmer(ScenarioSource):
        name, stream = "calmer", 95
        episodes = 0

        def scenario(self, slot, streams, config):
            out = config.wind.sample(streams)
            if streams.generator(self.stream).random() < 0.5:
                out["wind"] = out["wind"] * np.array([1.0, 0.5, 1.0])
            Calmer.episodes += 1
            return out

    monkeypatch.setitem(EPISODE_STREAMS, "calmer", Calmer.stream)
    monkeypatch.setitem(SOURCES, "calmer", Calmer)
    test_every_source_has_its_declared_stream()
    venv = WingDeploySB3VecEnv(num_envs=4, source=Calmer())
    venv.seed(0)
    venv.reset()
    plain = WingDeploySB3VecEnv(num_envs=4)
    plain.seed(0)
    plain.reset()
    ratio = [
        s["wind"][1] / p["wind"][1]
        for s, p in zip(venv.batch.scenarios, plain.batch.scenarios, strict=True)
    ]
    assert set(np.round(ratio, 12)) <= {0.5, 1.0}
    argv = ["--timesteps", "256", "--n-envs", "4", "--out", str(tmp_path / "r"), "--quiet"]
    argv += ["--no-final-eval", "--no-progress-bar", "--val-episodes", "2"]
    argv += ["--hyperparams", "n_steps:64", "batch_size:128", "n_epochs:1"]
    Calmer.episodes = 0
    train_main(argv, source=Calmer())
    assert Calmer.episodes >= 4  # every training reset came from it


def test_every_source_describes_itself_as_plain_data():
    """A source's description (config.json's ``training_source``) names it and its parameters,
    is JSON, and tells different sources apart."""
    import json

    pool = [{"seed": 5, "wind": [1.0, 2.0, 0.0]}, {"seed": 6, "wind": [0.0, -3.0, 0.0]}]
    described = [
        DISTRIBUTION.describe(),
        CornerMixture(0.3).describe(),
        CornerMixture(0.3, STRONG_CORNER).describe(),
        CornerMixture(0.4).describe(),
        FailureReplay(0.5, 64).describe(),
        FailureReplay(0.5, 64, inner=CornerMixture(0.3)).describe(),
        FixedPool(pool).describe(),
        FixedPool(pool[:1]).describe(),
    ]
    texts = [json.dumps(d, sort_keys=True) for d in described]
    assert len(set(texts)) == len(texts)
    assert described[0] == {"name": "distribution"}
    assert described[5]["inner"] == described[1]
    assert all(d["name"] in SOURCES for d in described)


@pytest.mark.slow
def test_a_run_records_its_source_and_resumes_only_with_it(tmp_path, capsys):
    """train.py writes the training-scenario source into config.json; ``--resume`` without it
    (or with another) is refused before any file changes, with the same one it continues."""
    import json

    from agents.training import main as train_main

    out = tmp_path / "r"
    argv = ["--timesteps", "256", "--n-envs", "4", "--out", str(out), "--quiet"]
    argv += [
        "--no-final-eval",
        "--no-progress-bar",
        "--val-episodes",
        "2",
        "--checkpoint-freq",
        "128",
    ]
    argv += ["--hyperparams", "n_steps:64", "batch_size:128", "n_epochs:1"]
    train_main(argv, source=CornerMixture(0.25))
    cfg = out / "config.json"
    assert json.loads(cfg.read_text())["training_source"] == json.loads(
        json.dumps(CornerMixture(0.25).describe())
    )
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    more = [*argv[: argv.index("--timesteps")], "--timesteps", "512", *argv[2:], "--resume"]
    for source in (None, CornerMixture(0.5)):
        with pytest.raises(SystemExit) as e:
            train_main(more, source=source)
        assert e.value.code == 2
        assert "training-scenario source" in capsys.readouterr().err
        assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    train_main(more, source=CornerMixture(0.25))
    assert json.loads(cfg.read_text())["resumed"]
