"""The seed ranges of training, validation, evaluation and every shipped scenario set are
disjoint, and training draws only from its own."""

from __future__ import annotations

import itertools

import pytest

from agents import scenarios
from agents.scenarios.seeds import (
    MAX_TRAIN_SEED,
    RETIRED,
    SEED_RANGES,
    check_training_seed,
    range_of,
)
from agents.training import cli, run


def test_ranges_are_disjoint():
    items = sorted(SEED_RANGES.items(), key=lambda kv: kv[1][0])
    for (a, (lo_a, hi_a)), (b, (lo_b, hi_b)) in itertools.pairwise(items):
        assert lo_a < hi_a <= lo_b < hi_b, (a, b)
    for (a, ra), (b, rb) in itertools.combinations(SEED_RANGES.items(), 2):
        assert ra[1] <= rb[0] or rb[1] <= ra[0], (a, b)
    # the retired v0 sets used 2e9 + k (k < 1000): no range reuses those streams
    for lo, hi in SEED_RANGES.values():
        assert hi <= 2_000_000_000 or lo >= 2_000_001_000
    assert range_of(2_000_000_000) is None
    # nor those of the retired v1 sets, or of any retired range
    for name, (lo, hi) in SEED_RANGES.items():
        for old, (rlo, rhi) in RETIRED.items():
            assert hi <= rlo or lo >= rhi, (name, old)
    assert range_of(2_100_000_000) is None and range_of(1_100_000_000) is None


@pytest.mark.slow
def test_every_shipped_set_and_train_py_set_lies_in_its_own_range():
    seen: dict[int, str] = {}
    sets = {name: scenarios.load_scenarios(name) for name in scenarios.SCENARIO_SETS}
    sets["train.py validation"] = run.validation_scenarios(cli.LIMITS["val_episodes"][1])
    sets["train.py evaluation"] = run.evaluation_scenarios(cli.LIMITS["eval_episodes"][1])
    expected = {"train.py validation": "validation-random-v2", "train.py evaluation": "evaluation"}
    for name, sset in sets.items():
        for s in sset:
            assert range_of(s["seed"]) == expected.get(name, name), (name, s["seed"])
            if name in ("train.py validation",) or name == "validation-random-v2":
                continue  # the shipped validation-random-v2 is train.py's first 1000
            assert s["seed"] not in seen, (name, seen.get(s["seed"]))
            seen[s["seed"]] = name
    first = run.validation_scenarios(1000)
    assert first == scenarios.load_scenarios("validation-random-v2")


def test_training_env_seeds_stay_in_the_training_range():
    hi = MAX_TRAIN_SEED + cli.LIMITS["n_envs"][1] - 1
    assert check_training_seed(hi) == hi
    assert hi < SEED_RANGES["training"][1]
    with pytest.raises(ValueError, match="reserved"):
        check_training_seed(SEED_RANGES["evaluation"][0])


def test_training_resets_draw_no_seed_outside_the_training_range(tmp_path, monkeypatch):
    """Every reset of a training sub-environment (first, autoreset, after VecNormalize or a
    model's seeding) gets a seed of the training range or continues its stream (None)."""
    from deploy_env.envs.sb3 import WingDeploySB3VecEnv

    seen = []
    original = WingDeploySB3VecEnv._reset_index

    def spy(self, i, seed, options):
        seen.append(seed)
        return original(self, i, seed, options)

    monkeypatch.setattr(WingDeploySB3VecEnv, "_reset_index", spy)
    argv = ["--timesteps", "512", "--seed", str(MAX_TRAIN_SEED), "--out", str(tmp_path / "r")]
    argv += ["--n-envs", "4", "--no-final-eval", "--no-progress-bar", "--quiet"]
    argv += ["--val-episodes", "2", "--hyperparams", "n_steps:64", "batch_size:128", "n_epochs:1"]
    cli.main(argv)
    given = [s for s in seen if s is not None]
    assert len(seen) > 8 and given  # first resets seeded, autoresets continue the stream
    lo, hi = SEED_RANGES["training"]
    assert all(lo <= int(s) < hi for s in given), sorted(set(given))[-5:]
    assert set(given) <= set(range(MAX_TRAIN_SEED, MAX_TRAIN_SEED + 4))
