"""What ``scripts/tune.py`` searches and where its study lives.

* :func:`sample`: the search space of each algorithm (``suggest(name, kind, space)`` draws one
  value: ``kind`` ``"cat"`` from a list, ``"log"`` log-uniform in a range); the result is RL Zoo
  hyperparameters (``lin_<x>``, ``"dict(net_arch=...)"``).
* :func:`yaml_params`: the same space's parameters of a YAML configuration (the defaults,
  enqueued as a study's first trial, so that the defaults are scored by the same protocol).
* :func:`make_storage`: ``--storage`` as an RDB URL (``sqlite:///path.db``,
  ``postgresql://user@host/db``, ...; with a heartbeat, so that a trial of a worker that died is
  marked failed) or as a journal file (Optuna's ``JournalStorage`` over a
  ``JournalFileBackend``: an append-only log with a file lock, for several processes or
  machines on a shared filesystem).
* :func:`trials_csv` and :func:`best_yaml`: the study's files.
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

NETS = {
    "small": "dict(net_arch=[64, 64])",
    "medium": "dict(net_arch=[128, 128])",
    # ppo.yml's: a mirror-invariant 64 layer, then 64 (agents/policies/mirror.py); the study of
    # ppo.yml's values searched small and medium only
    "mirror": "dict(net_arch=[64], features_extractor_class=MirrorInvariant)",
}
# RecurrentPPO's networks (sb3-contrib's MlpLstmPolicy): an LSTM of 32 or 64 units in the
# actor (ppo_lstm.yml's is "lstm32"), the critic an MLP on the same features, then the layers
LSTM_NETS = {
    f"lstm{units}{'' if arch == [64] else '_' + 'x'.join(map(str, arch))}": (
        f"dict(net_arch={arch}, lstm_hidden_size={units}, enable_critic_lstm=False, "
        "shared_lstm=False)"
    )
    for units in (32, 64)
    for arch in ([64], [64, 64])
}
MIRROR_NORMALIZE = "{'norm_obs': True, 'norm_reward': False, 'mirror': True}"
QUANTILES = 25  # QR-DQN's quantiles (qrdqn.yml), kept in every network of its space


def nets(algo: str) -> dict:
    """The networks (name: RL Zoo ``policy_kwargs``) the study of ``algo`` chooses from."""
    if algo == "ppo_lstm":
        return LSTM_NETS
    if algo == "qrdqn":
        return {k: f"{v[:-1]}, n_quantiles={QUANTILES})" for k, v in NETS.items()}
    return NETS


RDB_SCHEMES = ("sqlite", "postgresql", "mysql", "mariadb", "oracle", "mssql")


def sample(algo: str, suggest) -> dict:
    """Hyperparameters of one trial; ``suggest(name, kind, choices_or_range)``."""
    if algo in ("ppo", "ppo_lstm"):
        # every point must leave train.py's default run within its 10 minutes on 2 cores: CPU
        # of 65k PPO steps (32 envs, n_steps 64) measured at 12 s for 10 epochs of batch 256
        # [64, 64] (ppo.yml), 14 s with [128, 128], 17 s with 20 epochs, 7 s for 5 epochs of
        # 512; so no batch 128 and at most 15 epochs (the costliest point ~1.4x ppo.yml's)
        hp = {
            "n_steps": suggest("n_steps", "cat", [32, 64, 128]),
            "batch_size": suggest("batch_size", "cat", [256, 512, 1024]),
            "n_epochs": suggest("n_epochs", "cat", [5, 10, 15]),
            "gamma": suggest("gamma", "cat", [0.98, 0.99, 0.995, 0.999]),
            "gae_lambda": suggest("gae_lambda", "cat", [0.9, 0.95, 0.98, 1.0]),
            "learning_rate": suggest("learning_rate", "log", (1e-4, 3e-3)),
            "ent_coef": suggest("ent_coef", "cat", [0.0, 1e-4, 1e-3, 1e-2]),
            "clip_range": suggest("clip_range", "cat", [0.1, 0.2, 0.3]),
        }
        hp["policy_kwargs"] = _suggest_net(algo, suggest)
    elif algo == "a2c":
        hp = {
            "n_steps": suggest("n_steps", "cat", [5, 8, 16, 32]),
            "gamma": suggest("gamma", "cat", [0.98, 0.99, 0.995, 0.999]),
            "gae_lambda": suggest("gae_lambda", "cat", [0.9, 0.95, 1.0]),
            "learning_rate": suggest("learning_rate", "log", (1e-4, 3e-3)),
            # PPO's choices: 0 (a2c.yml's, RL Zoo's) is one of them
            "ent_coef": suggest("ent_coef", "cat", [0.0, 1e-4, 1e-3, 1e-2]),
            "policy_kwargs": _suggest_net(algo, suggest),
        }
    else:  # dqn, qrdqn
        hp = {
            "learning_rate": suggest("learning_rate", "log", (1e-4, 3e-3)),
            "batch_size": suggest("batch_size", "cat", [64, 128, 256]),
            "gamma": suggest("gamma", "cat", [0.98, 0.99, 0.995]),
            # with dqn.yml's 4 gradient steps per update (8 envs): 1/8 or 1/16 of a gradient
            # step per transition, never costlier than dqn.yml; train_freq 1 (1/2) made a trial
            # and a run about 10x dearer (35 min for 300k steps of one 2026-12-23 trial)
            "train_freq": suggest("train_freq", "cat", [4, 8]),
            "target_update_interval": suggest("target_update_interval", "cat", [500, 1000, 5000]),
            "exploration_fraction": suggest("exploration_fraction", "cat", [0.05, 0.1, 0.2]),
            "exploration_final_eps": suggest("exploration_final_eps", "cat", [0.0, 0.01, 0.02]),
            "policy_kwargs": _suggest_net(algo, suggest),
        }
    if "MirrorInvariant" in hp["policy_kwargs"]:
        # the invariant network needs mirror-symmetric normalization statistics (as ppo.yml)
        hp["normalize"] = MIRROR_NORMALIZE
    if "learning_rate" in hp and suggest("lr_schedule", "cat", ["constant", "linear"]) == "linear":
        hp["learning_rate"] = f"lin_{hp['learning_rate']:.3g}"
    return hp


def _suggest_net(algo: str, suggest) -> str:
    choices = nets(algo)
    return choices[suggest("net", "cat", list(choices))]


def _net_name(algo: str, policy_kwargs) -> str | None:
    text = str(policy_kwargs).replace(" ", "")
    for name, value in nets(algo).items():
        if value.replace(" ", "") == text:
            return name
    return None


def yaml_params(algo: str, hp: dict) -> dict:
    """The search-space parameters of the RL Zoo hyperparameters ``hp`` (e.g. the YAML's).

    ValueError naming the key if a value lies outside the space (a default that the study
    cannot enqueue)."""
    lr = hp.get("learning_rate", 3e-4)
    linear = isinstance(lr, str) and lr.startswith("lin_")
    values = {
        "learning_rate": float(lr[4:]) if linear else float(lr),
        "lr_schedule": "linear" if linear else "constant",
        "net": _net_name(algo, hp.get("policy_kwargs", NETS["small"])),
    }
    params: dict = {}

    def suggest(name, kind, space):
        v = values[name] if name in values else hp.get(name)
        if kind == "cat" and v not in space:
            raise ValueError(f"{name} {v!r} of the defaults is not one of the choices {space}")
        if kind == "log" and not (isinstance(v, int | float) and space[0] <= v <= space[1]):
            raise ValueError(f"{name} {v!r} of the defaults is outside the range {space}")
        params[name] = v
        return v

    sample(algo, suggest)
    return params


def params_hyperparams(algo: str, params: dict) -> dict:
    """The RL Zoo hyperparameters of a trial's parameters."""
    return sample(algo, lambda name, kind, space: params[name])


# ------------------------------------------------------------------------------ storage
def make_storage(text: str | None):
    """Optuna storage of ``--storage`` (None: in memory); ValueError with the reason."""
    if text is None:
        return None
    import optuna

    if "://" in text:
        scheme = text.split("://", 1)[0].split("+", 1)[0].lower()
        if scheme not in RDB_SCHEMES:
            raise ValueError(
                f"unknown URL scheme {scheme!r}; give an RDB URL ({', '.join(RDB_SCHEMES)}) or "
                "the path of a journal file"
            )
        import warnings

        with warnings.catch_warnings():  # the heartbeat is "experimental" in optuna 3-5
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return optuna.storages.RDBStorage(text, heartbeat_interval=60, grace_period=180)
    from optuna.storages.journal import JournalFileBackend, JournalStorage

    p = Path(text)
    if p.is_dir():
        raise ValueError("is a directory; give the path of a journal file")
    if not p.parent.is_dir():
        raise ValueError(f"directory {p.parent} does not exist")
    if p.is_file():
        with open(p, "rb") as f:
            if f.read(16) == b"SQLite format 3\x00":
                raise ValueError(f"is an SQLite database; give it as sqlite:///{p}")
    return JournalStorage(JournalFileBackend(str(p)))


# ------------------------------------------------------------------------------ outputs
def trial_rows(trials) -> list[dict]:
    """One row per Optuna trial: number, state, value, seconds, the validation reports, the
    hyperparameters (RL Zoo) and where the trial came from."""
    rows = []
    for t in trials:
        hp = t.user_attrs.get("hyperparams") or {}
        seconds = (
            (t.datetime_complete - t.datetime_start).total_seconds()
            if t.datetime_complete is not None and t.datetime_start is not None
            else math.nan
        )
        steps = sorted(t.intermediate_values)
        rows.append(
            {
                "trial": t.number,
                "state": t.state.name.lower(),
                "value": t.value if t.value is not None else math.nan,
                "seconds": round(seconds, 1),
                "source": t.user_attrs.get("source", "sampler"),
                "reports": len(steps),
                "last_report": t.intermediate_values[steps[-1]] if steps else math.nan,
                "timesteps": t.user_attrs.get("num_timesteps", ""),
                **hp,
            }
        )
    return rows


def csv_text(rows: list[dict]) -> str:
    first = ("trial", "state", "value", "seconds", "source", "reports", "last_report")
    keys = list(first) + sorted({k for r in rows for k in r} - set(first))
    buf = io.StringIO()
    w = csv.DictWriter(buf, keys, restval="")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def summary(rows: list[dict]) -> dict:
    """Counts, the best row and the defaults' row of a study's rows."""
    done = [r for r in rows if r["state"] == "complete" and not math.isnan(r["value"])]
    best = max(done, key=lambda r: r["value"]) if done else None
    default = next((r for r in rows if r["source"] == "defaults"), None)
    return {
        "trials": len(rows),
        "complete": len(done),
        "pruned": sum(r["state"] == "pruned" for r in rows),
        "failed": sum(r["state"] == "fail" for r in rows),
        "running": sum(r["state"] in ("running", "waiting") for r in rows),
        "best": best,
        "default": default,
    }


def best_yaml(env_id: str, best_hp: dict, header: list[str]) -> str:
    import yaml

    text = "".join(f"# {line}\n" if line else "#\n" for line in header)
    return text + yaml.safe_dump({env_id: best_hp}, sort_keys=False)


def hp_flags(hp: dict) -> list[str]:
    """``--hyperparams`` items of train.py for ``hp``."""
    return [f"{k}:{json.dumps(v)}" for k, v in hp.items()]
