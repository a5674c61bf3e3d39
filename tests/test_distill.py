"""agents.training.distill: the pool, the recorded trajectories, the assignment of teachers,
the cloning, the DAgger labels and the student's run directory."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.evaluation import evaluate
from agents.policies.learned import load_policy
from agents.scenarios.seeds import MAX_TRAIN_SEED, SEED_RANGES, range_of
from agents.training import distill
from agents.training import main as train_main

FAST = ["--n-envs", "4", "--no-final-eval", "--no-progress-bar", "--quiet", "--val-episodes", "4",
        "--hyperparams", "n_steps:128", "batch_size:256", "n_epochs:2"]  # fmt: skip


@pytest.fixture(scope="module")
def teachers(tmp_path_factory):
    root = tmp_path_factory.mktemp("teachers")
    runs = []
    for seed in (0, 1):
        out = root / f"ppo_seed{seed}"
        train_main(["--timesteps", "1024", "--seed", str(seed), "--out", str(out), *FAST])
        runs.append(str(out / "best"))
    return runs


@pytest.fixture(scope="module")
def scenarios():
    return distill.pool_scenarios(6, 6)


def test_pool_lies_in_the_training_range_and_its_corner(scenarios):
    seeds = [s["seed"] for s in scenarios]
    assert len(set(seeds)) == 12
    assert all(range_of(s) == "training" for s in seeds)
    assert min(seeds) > MAX_TRAIN_SEED + 1024  # no seed train.py gives a sub-environment
    assert max(seeds) < SEED_RANGES["training"][1]
    corner = np.array([s["wind"] for s in scenarios[6:]])
    assert np.all((corner[:, 0] >= 0) & (corner[:, 0] <= 15))
    assert np.all((corner[:, 1] >= 16.5) & (corner[:, 1] <= 18))
    assert distill.pool_scenarios(6, 6) == scenarios  # reproducible


@pytest.mark.slow
def test_recorded_trajectories_replay_the_policy(teachers, scenarios):
    policy = load_policy(teachers[0])
    traj = distill.record(policy, scenarios)
    ref = evaluate(policy, scenarios)
    assert np.diff(traj.offsets).tolist() == [r["length"] for r in ref]
    assert traj.returns.tolist() == [r["return"] for r in ref]
    assert traj.success.tolist() == [r["success"] for r in ref]
    # each recorded action is the policy's action on the recorded observation
    a, _ = policy.predict(traj.obs, deterministic=True)
    np.testing.assert_array_equal(a, traj.act)
    # the first observation of each deployment is its reset observation (time 0)
    from agents.policies.fixed_gamma import OBS_TIME

    assert np.all(traj.obs[traj.offsets[:-1], OBS_TIME] == 0.0)
    assert np.all(np.delete(traj.obs[:, OBS_TIME], traj.offsets[:-1]) > 0.0)


@pytest.mark.slow
def test_cache_returns_the_same_records(teachers, scenarios, tmp_path):
    a = distill.teacher_trajectories(teachers[0], scenarios, tmp_path)
    assert len(list(tmp_path.glob("*.npz"))) == 1
    b = distill.teacher_trajectories(teachers[0], scenarios, tmp_path)
    for k in a.__dict__:
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
    # another scenario list is another entry
    distill.teacher_trajectories(teachers[0], scenarios[:3], tmp_path)
    assert len(list(tmp_path.glob("*.npz"))) == 2


def test_assignment_keeps_the_init_where_it_completes():
    returns = np.array([[1.0, -5.0, -5.0, 2.0], [3.0, 1.0, -6.0, 0.5], [0.0, 2.0, -7.0, -9.0]])
    success = np.array([[1, 0, 0, 1], [1, 1, 0, 1], [1, 1, 0, 0]], dtype=bool)
    # init 0 completes 0 and 3; 1 is patched by the best completer (2); nothing completes 2
    np.testing.assert_array_equal(distill.assign(returns, success, 0), [0, 2, 0, 0])
    np.testing.assert_array_equal(distill.assign(returns, success, 2), [2, 2, 2, 0])


def test_assigned_data_takes_each_deployments_teacher_rows():
    def traj(v, lengths):
        off = np.concatenate([[0], np.cumsum(lengths)])
        n = int(off[-1])
        return distill.Trajectories(
            np.full((n, 2), v, np.float32), np.full(n, v, np.int8), off,
            np.zeros(len(lengths)), np.ones(len(lengths), bool),
        )  # fmt: skip

    trajs = [traj(0, [2, 3]), traj(1, [4, 1])]
    obs, act, patched = distill.assigned_data(trajs, np.array([1, 0]), init=0)
    assert act.tolist() == [1, 1, 1, 1, 0, 0, 0]
    assert patched.tolist() == [True] * 4 + [False] * 3
    assert obs.shape == (7, 2)


@pytest.mark.slow
def test_cloning_fits_the_labels_and_is_reproducible(teachers, scenarios):
    traj = distill.record(load_policy(teachers[0]), scenarios[:4])
    flipped = 1 - traj.act.astype(np.int64)  # the other teacher's opposite actions
    runs = []
    for _ in range(2):
        student = load_policy(teachers[1])
        losses = distill.clone(student, traj.obs, flipped, np.ones(len(flipped)),
                               epochs=40, lr=3e-3, batch=256, seed=0)  # fmt: skip
        a, _ = student.predict(traj.obs, deterministic=True)
        runs.append((losses, a))
    (losses, a), (losses2, a2) = runs
    assert losses[-1] < 0.5 * losses[0]
    assert np.mean(a == flipped) > 0.95
    assert losses == losses2
    np.testing.assert_array_equal(a, a2)


@pytest.mark.slow
def test_student_run_directory_and_dagger_labels(teachers, scenarios, tmp_path):
    out = tmp_path / "student"
    rec = distill.distill(teachers, teachers[1], out, scenarios, epochs=2, batch=512,
                          dagger_rounds=1, log=lambda *_: None)  # fmt: skip
    student = load_policy(out)
    assert (out / "vecnormalize.pkl").read_bytes() == (
        open(teachers[1] + "/vecnormalize.pkl", "rb").read()
    )
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["args"]["algo"] == "ppo" and cfg["distillation"]["init"] == teachers[1]
    assert len(rec["rounds"]) == 2 and rec["rounds"][1]["pairs"] > rec["rounds"][0]["pairs"]
    evaluate(student, scenarios[:2])  # runs as any ppo: run
    # the DAgger labels are the assigned teacher's actions on the student's observations
    t0 = load_policy(teachers[0])
    label = distill._labeler({0: t0}, {s["seed"]: 0 for s in scenarios})
    own = distill.record(student, scenarios[:3], label)
    a, _ = t0.predict(own.obs, deterministic=True)
    np.testing.assert_array_equal(a, own.act)


@pytest.mark.slow
@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"epochs": 0}, r"epochs must be an integer in \[1, 10000\]"),
        ({"lr": 0.0}, "lr must be"),
        ({"lr": float("nan")}, "lr must be"),
        ({"batch": 0}, "batch must be"),
        ({"patch_weight": -1.0}, "patch_weight must be"),
        ({"dagger_rounds": -1}, "dagger_rounds must be"),
        ({"seed": -1}, "seed must be"),
        ({"seed": 1.5}, "seed must be"),
    ],
)
def test_bad_settings_name_the_parameter(teachers, scenarios, tmp_path, kwargs, message):
    with pytest.raises(ValueError, match=message):
        distill.distill(teachers, teachers[0], tmp_path / "s", scenarios, **kwargs)
    assert not (tmp_path / "s").exists()


@pytest.mark.slow
def test_bad_pool_and_init_are_refused(teachers, scenarios, tmp_path):
    with pytest.raises(ValueError, match="n_plain must be"):
        distill.pool_scenarios(-1, 3)
    with pytest.raises(ValueError, match="family must be one of"):
        distill.pool_scenarios(1, 1, family="calm")
    with pytest.raises(ValueError, match="init must be one of the teachers"):
        distill.distill(teachers, "runs/elsewhere/best", tmp_path / "s", scenarios)
    with pytest.raises(ValueError, match="the pool is empty"):
        distill.distill(teachers, teachers[0], tmp_path / "s", [])


def test_command_line_refuses_bad_input(capsys, tmp_path):
    with pytest.raises(SystemExit):
        distill.main(["prepare", "--teachers", str(tmp_path / "none*"), "--cache", str(tmp_path)])
    assert "no run directory matches" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        distill.main(["student", "--teachers", str(tmp_path), "--cache", str(tmp_path)])
    assert "student needs --init" in capsys.readouterr().err


def test_a_variants_teacher_records_run_under_its_aircraft_and_are_cached_apart(
    tmp_path, monkeypatch
):
    """``--variant note``: the pool is recorded under the note's parameter changes, and its
    records never stand in for the default environment's (nor the reverse)."""
    import agents.policies.learned as learned

    run = tmp_path / "run"
    run.mkdir()
    (run / "model.zip").write_bytes(b"the same model files")
    calls = []

    def fake_record(actor, scenarios, labeler=None, env_kwargs=None):
        calls.append(env_kwargs)
        n = len(scenarios)
        return distill.Trajectories(
            np.zeros((n, 13), np.float32), np.zeros(n, np.int8), np.arange(n + 1),
            np.full(n, float(len(calls))), np.zeros(n, bool),
        )  # fmt: skip

    monkeypatch.setattr(distill, "record", fake_record)
    monkeypatch.setattr(learned, "load_policy", lambda run: None)
    pool = distill.pool_scenarios(3, 0, "note")
    note = dict(distill.FAMILIES["note"].env_kwargs)
    assert note == {"variant": "WingDeployNote"}
    cache = tmp_path / "cache"
    first = distill.teacher_trajectories(str(run), pool, cache)
    on_note = distill.teacher_trajectories(str(run), pool, cache, note)
    again = distill.teacher_trajectories(str(run), pool, cache, note)
    assert calls == [None, note]  # the third came from the cache
    assert len(list(cache.glob("*.npz"))) == 2
    assert first.returns[0] == 1.0 and on_note.returns[0] == again.returns[0] == 2.0
