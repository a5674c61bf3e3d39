"""The seed ranges of training, validation, evaluation and every shipped scenario set are
disjoint, and training draws only from its own; the pools inside the training range and the
episode's child streams are declared once (agents/scenarios/seeds.py, deploy_env/streams.py)
and disjoint too."""

from __future__ import annotations

import ast
import itertools
from pathlib import Path

import pytest

from agents import scenarios
from agents.scenarios import seeds as seed_pools
from agents.scenarios.seeds import (
    EPISODE_STREAMS,
    MAX_TRAIN_ENVS,
    MAX_TRAIN_SEED,
    RETIRED,
    SEED_RANGES,
    TRAINING_POOLS,
    check_training_seed,
    range_of,
)
from agents.training import cli, run
from deploy_env import seed_sequence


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


# ---- the pools inside the training range and the episode streams, all declared in seeds.py ----
ROOT = Path(__file__).resolve().parents[1]
SOURCES = [*(ROOT / "deploy_env").rglob("*.py"), *(ROOT / "agents").rglob("*.py")]
SOURCES += [*(ROOT / "scripts").rglob("*.py"), *(ROOT / "experiments").rglob("*.py")]
SOURCES += [ROOT / "train.py"]


def test_training_pools_lie_in_the_training_range_and_are_disjoint():
    lo_t, hi_t = SEED_RANGES["training"]
    for name, (lo, hi) in TRAINING_POOLS.items():
        assert lo_t <= lo < hi <= hi_t, name
        assert range_of(lo) == range_of(hi - 1) == "training", name
    for (a, ra), (b, rb) in itertools.combinations(TRAINING_POOLS.items(), 2):
        assert ra[1] <= rb[0] or rb[1] <= ra[0], (a, b)
    # train.py's sub-environments (--seed + i) stay in their pool
    assert TRAINING_POOLS["train.py"] == (0, MAX_TRAIN_SEED + MAX_TRAIN_ENVS)
    assert cli.LIMITS["seed"][1] == MAX_TRAIN_SEED and cli.LIMITS["n_envs"][1] == MAX_TRAIN_ENVS


def _pool_of(first: int, count: int) -> str:
    names = [n for n, (lo, hi) in TRAINING_POOLS.items() if lo <= first and first + count <= hi]
    assert len(names) == 1, (first, count, names)
    return names[0]


def test_every_pool_of_the_code_draws_from_its_declared_range():
    from agents.training import distill
    from agents.training.release_option import data as release_option_data

    used = {}
    for pool, parts in release_option_data.POOLS.items():
        for _, first, count in parts:
            name = _pool_of(first, count)
            assert name.startswith("release-option-"), (pool, name)
            assert name not in used, (pool, used.get(name))
            used[name] = pool
    assert release_option_data.CORNER_SEED0 == seed_pools.pool_base("release-option-corner-pos")
    for part, first in distill.POOL_SEEDS.items():
        assert _pool_of(first, distill.POOL_PART) == f"distill-{part}"
    seeds = [s["seed"] for s in distill.pool_scenarios(3, 3)]
    assert [range_of(s) for s in seeds] == ["training"] * 6
    assert {_pool_of(s, 1) for s in seeds} == {"distill-plain", "distill-corner"}
    # the release option's validation pool no longer shares the distillation's seeds
    val = {s["seed"] for s in release_option_data.pool("val", limit=5)}
    corner = {s["seed"] for s in distill.pool_scenarios(0, 5)}
    assert not val & corner
    assert _pool_of(min(val), len(val)) == "release-option-val"


def test_no_seed_range_is_written_outside_seeds_py():
    """A seed-sized integer (1e8 up to the user range's end) is written in no module but
    seeds.py: every range and pool is taken from there (floats like the 1e9 'never' are no
    seeds).  The seed hash's constants (``deploy_env/seed_sequence.py``'s ``_INIT_*``,
    ``_MULT_*`` and ``_MIX_MULT_*``, NumPy's SeedSequence's) are multipliers, not seeds."""
    hash_constants = {
        v
        for k, v in vars(seed_sequence).items()
        if k.startswith(("_INIT_", "_MULT_", "_MIX_MULT_"))
    }
    assert len(hash_constants) == 6
    found = []
    for path in SOURCES:
        if path == ROOT / "agents" / "scenarios" / "seeds.py":
            continue
        allowed = hash_constants if path.name == "seed_sequence.py" else set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and type(node.value) is int:
                if node.value in allowed:
                    continue
                if 10**8 <= abs(node.value) <= SEED_RANGES["user"][1]:
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.value}")
    assert not found, found


def test_every_child_stream_number_is_declared_once():
    """The episode's child streams: the wind components', the non-component ones of
    deploy_env.streams (the env's among them) and the training sources' of seeds.py are
    distinct; no module draws from a child by a literal number."""
    from deploy_env.envs import streams as env_streams
    from deploy_env.streams import RESERVED_STREAMS
    from deploy_env.wind.distribution import WIND_COMPONENTS

    numbers = [c.stream for c in WIND_COMPONENTS] + list(RESERVED_STREAMS)
    numbers += list(EPISODE_STREAMS.values())
    assert len(numbers) == len(set(numbers)), numbers
    assert {env_streams.STREAM_RANDOMIZE, env_streams.STREAM_SENSOR_NOISE} <= set(RESERVED_STREAMS)
    literal = []
    for path in SOURCES:
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "generator"
                and node.args
                and isinstance(node.args[0], ast.Constant)
            ):
                literal.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not literal, literal
