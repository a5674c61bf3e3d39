"""scripts/tune.py: a study shared through a journal file (workers join it and stop at
--total-trials), the defaults as its first trial, median pruning on the validation reports,
the random-search fallback without optuna, and the study's files."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import pytest
import yaml
from scripts_module import load_script

from agents.policies.learned import ALGOS, ENV_ID
from agents.training.hyperparams import check_hyperparams, load_hyperparams
from agents.training.tuning import params_hyperparams, sample, yaml_params

ROOT = Path(__file__).resolve().parents[1]
TINY = ["--timesteps", "256", "--n-envs", "2", "--reports", "2", "--val-episodes", "2"]


def load_tune():
    return load_script("tune")


def read_rows(out: Path) -> list[dict]:
    with open(out / "trials.csv", newline="") as f:
        return list(csv.DictReader(f))


def fake_train(values_of):
    """A stand-in for train.main: reports ``values_of(hp)`` as the validation returns."""

    def main(argv, on_validate=None):
        hp = {}
        for item in argv[argv.index("--hyperparams") + 1 :]:
            key, _, value = item.partition(":")
            hp[key] = yaml.safe_load(value)
        timesteps = int(argv[argv.index("--timesteps") + 1])
        values = values_of(hp)
        for k, v in enumerate(values):
            if on_validate is not None:
                step = (k + 1) * timesteps // len(values)
                on_validate({"step": step, "mean_return": v})
        return {"best_val_return": max(values), "num_timesteps": timesteps, "best_step": 0}

    return main


@pytest.mark.parametrize("algo", ALGOS)
def test_every_algorithms_defaults_are_a_point_of_its_search_space(algo):
    """Every study enqueues its YAML's values as trial 0 (tuned alike: the defaults scored by
    the same protocol), which needs them inside the space; and back to the same values."""
    hp = load_hyperparams(algo)
    back = params_hyperparams(algo, yaml_params(algo, hp))
    assert back == {k: hp[k] for k in back}


def test_the_defaults_map_into_the_search_space_and_back():
    hp = load_hyperparams("ppo")
    params = yaml_params("ppo", hp)
    back = params_hyperparams("ppo", params)
    for key, value in back.items():
        if key == "learning_rate" and isinstance(value, str):  # lin_<x>, printed to 3 digits
            assert float(value[4:]) == pytest.approx(float(str(hp[key])[4:]), rel=1e-3)
        else:
            assert value == hp[key], key
    linear = {**hp, "learning_rate": "lin_1e-3"}
    assert params_hyperparams("ppo", yaml_params("ppo", linear))["learning_rate"] == "lin_0.001"
    check_hyperparams("ppo", {**hp, **back})
    with pytest.raises(ValueError, match="n_steps 48 of the defaults"):
        yaml_params("ppo", {**hp, "n_steps": 48})


@pytest.mark.slow
def test_two_invocations_share_a_journal_study_and_stop_at_total_trials(tmp_path, capsys):
    pytest.importorskip("optuna")
    tune = load_tune()
    journal, out = tmp_path / "study.journal", tmp_path / "out"
    common = [*TINY, "--storage", str(journal), "--out", str(out), "--total-trials", "2"]
    tune.main(["--trials", "1", *common])
    assert len(read_rows(out)) == 1
    tune.main(["--trials", "5", *common])  # joins the study, runs one trial, stops at 2
    rows = read_rows(out)
    assert [r["trial"] for r in rows] == ["0", "1"]
    assert [r["source"] for r in rows] == ["defaults", "sampler"]
    assert all(r["state"] == "complete" for r in rows)
    import optuna

    study = optuna.load_study(
        study_name="tune_ppo",
        storage=optuna.storages.JournalStorage(
            optuna.storages.journal.JournalFileBackend(str(journal))
        ),
    )
    assert len(study.trials) == 2
    defaults = yaml_params("ppo", load_hyperparams("ppo"))
    assert study.trials[0].params == pytest.approx(defaults)
    for t in study.trials:  # the validations are the intermediate values, steps 0, 1, ...
        assert sorted(t.intermediate_values) == list(range(len(t.intermediate_values)))
        assert t.value == pytest.approx(max(t.intermediate_values.values()))
    text = (out / "best.yml").read_text()
    assert "trials: 2 (2 complete, 0 pruned, 0 failed)" in text
    assert "defaults (agents/hyperparams/ppo.yml): trial 0" in text
    best = yaml.safe_load(text)[ENV_ID]
    assert best == study.best_trial.user_attrs["hyperparams"]
    check_hyperparams("ppo", best)
    capsys.readouterr()
    rescore = load_script("tune_rescore")
    rescore.main(["--out", str(out), "--episodes", "3"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert "scenarios 2..4 (the trials selected on 0..1)" in lines[0]
    assert [line.split(":")[0] for line in lines[1:]] == [
        "trial   0 (defaults)",
        "trial   1 (sampler)",
    ]
    assert "vs defaults" in lines[2] and "vs defaults" not in lines[1]
    tune.main(["--trials", "5", *common])  # the study is complete: no trial more
    assert "already has 2 >= --total-trials" in capsys.readouterr().out
    assert len(read_rows(out)) == 2
    with pytest.raises(SystemExit) as err:  # a worker with another protocol is refused
        tune.main(["--trials", "1", *common, "--timesteps", "512"])
    assert err.value.code == 2
    line = capsys.readouterr().err.strip()
    assert "\n" not in line and "timesteps 256 (this worker: 512)" in line


def test_median_pruning_on_the_validation_reports(tmp_path, monkeypatch):
    pytest.importorskip("optuna")
    tune = load_tune()
    defaults = load_hyperparams("ppo")

    def values(hp):  # the defaults validate high; every other trial low
        same = all(
            hp[k] == v for k, v in params_hyperparams("ppo", yaml_params("ppo", defaults)).items()
        )
        return [1.0, 1.0, 1.0] if same else [0.5, 0.4, 0.9]

    monkeypatch.setattr(tune.training, "main", fake_train(values))
    out = tmp_path / "out"
    tune.main(["--trials", "3", *TINY, "--out", str(out), "--prune-startup", "1"])
    rows = read_rows(out)
    assert [r["state"] for r in rows] == ["complete", "pruned", "pruned"]
    # pruned at the second report (--prune-warmup 1): below the defaults' 1.0 there
    assert [r["reports"] for r in rows] == ["3", "2", "2"]
    assert "trials: 3 (1 complete, 2 pruned, 0 failed)" in (out / "best.yml").read_text()


def test_the_last_validation_does_not_prune(tmp_path, monkeypatch):
    pytest.importorskip("optuna")
    tune = load_tune()
    calls = []

    def values(hp):  # the first trial validates high, the second low
        calls.append(hp)
        return [1.0, 1.0] if len(calls) == 1 else [0.5, 0.5]

    monkeypatch.setattr(tune.training, "main", fake_train(values))
    out = tmp_path / "out"
    argv = ["--trials", "2", *TINY, "--out", str(out), "--prune-startup", "1"]
    tune.main([*argv, "--prune-warmup", "1", "--no-default-trial"])
    # the second trial is below the first at its second report, but that is its last
    assert [r["state"] for r in read_rows(out)] == ["complete", "complete"]


def test_random_search_without_optuna(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "optuna", None)  # import optuna raises ImportError
    tune = load_tune()
    monkeypatch.setattr(tune.training, "main", fake_train(lambda hp: [hp["gamma"], 0.0]))
    out = tmp_path / "out"
    tune.main(["--trials", "4", *TINY, "--out", str(out)])
    rows = read_rows(out)
    assert [r["source"] for r in rows] == ["defaults"] + ["sampler"] * 3
    assert [float(r["value"]) for r in rows][0] == load_hyperparams("ppo")["gamma"]
    best = yaml.safe_load((out / "best.yml").read_text())[ENV_ID]
    assert best["gamma"] == max(float(r["value"]) for r in rows)
    with pytest.raises(SystemExit) as err:
        tune.main(["--trials", "1", *TINY, "--out", str(out), "--storage", "x.journal"])
    assert err.value.code == 2 and "--storage needs optuna" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--total-trials", "0"], "--total-trials must be >= 1"),
        (["--prune-warmup", "-1"], "--prune-warmup must be >= 0"),
        (["--storage", "redis://host"], "unknown URL scheme 'redis'"),
        (["--storage", "{tmp}"], "is a directory"),
        (["--storage", "{tmp}/no/such/dir/s.journal"], "does not exist"),
    ],
)
def test_bad_storage_and_counts_are_one_line(tmp_path, capsys, argv, message):
    pytest.importorskip("optuna")
    tune = load_tune()
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    with pytest.raises(SystemExit) as err:
        tune.main([*argv, "--out", str(tmp_path / "out")])
    line = capsys.readouterr().err.strip()
    assert err.value.code == 2 and "\n" not in line and message in line
    assert not (tmp_path / "out").exists()


def test_the_search_space_draws_valid_hyperparameters():
    import random

    rng = random.Random(1)
    for algo in ALGOS:
        for _ in range(20):
            hp = sample(
                algo,
                lambda n, kind, space: rng.choice(space) if kind == "cat" else rng.uniform(*space),
            )
            check_hyperparams(algo, hp, f"{algo} draw")


def test_rescore_refuses_a_directory_without_a_study(tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        load_script("tune_rescore").main(["--out", str(tmp_path)])
    line = capsys.readouterr().err.strip()
    assert err.value.code == 2 and "\n" not in line and "no trials.csv" in line
