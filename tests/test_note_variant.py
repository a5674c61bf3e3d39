"""The note's free-stream strip model, ``deploy_env/WingDeployNote-v2``: a variant defined by
its parameter changes (``crossflow_wake_velocity_ratio = 1``), how a user's arguments combine
with them, its scenario sets, and Fig. 4's interior maximum for it through the public
environment (docs/findings.md)."""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest

import deploy_env  # noqa: F401  (registers the ids)
from agents.evaluation import evaluate
from agents.policies.fixed_gamma import FixedGamma
from agents.scenarios import (
    SEED_RANGES,
    env_kwargs_for,
    load_scenarios,
    range_of,
    seed_base,
    validation_set_for,
)
from agents.scenarios.sets import FAMILIES
from agents.training.run import eval_env_kwargs, train_env_kwargs
from deploy_env import AircraftParams
from deploy_env.envs.config import TaskConfig, make_config
from deploy_env.envs.variants import DEFAULT_WIND, VARIANTS, variant_kwargs
from deploy_env.paper.studies import (
    DEADLINE,
    FIG4_BAND_DEG,
    FIG4_MARGIN,
    GRID_STEP,
    SHORT_DEADLINE,
    _v_star,
    interior_maximum,
)

NOTE = VARIANTS["WingDeployNote"]
NOTE_KW = {"variant": "WingDeployNote"}


def _changed_fields(a: AircraftParams, b: AircraftParams) -> list[str]:
    return [f.name for f in dataclasses.fields(a) if getattr(a, f.name) != getattr(b, f.name)]


# ------------------------------------------------------------------------------ the variant
def test_the_other_variants_are_unchanged():
    """The default and the wind variants: the same registered arguments and the same task."""
    assert AircraftParams().crossflow_wake_velocity_ratio == 0.3
    for name, v in VARIANTS.items():
        if name == "WingDeployNote":
            continue
        assert v.params == {}
        env = gym.make(v.id)
        expected = {} if v.wind == DEFAULT_WIND else {"wind": dataclasses.asdict(v.wind)}
        assert env.spec.kwargs == expected == variant_kwargs(v)
        assert env.unwrapped.config == TaskConfig(wind=v.wind)
        env.close()
    assert make_config() == TaskConfig()


def test_note_variant_changes_only_the_leeward_wake():
    assert NOTE.id == "deploy_env/WingDeployNote-v2"
    assert NOTE.params == {"crossflow_wake_velocity_ratio": 1.0} and NOTE.wind == DEFAULT_WIND
    env = gym.make(NOTE.id)
    assert env.spec.kwargs == NOTE_KW == variant_kwargs(NOTE)
    cfg = env.unwrapped.config
    env.close()
    assert cfg == TaskConfig(params=AircraftParams(crossflow_wake_velocity_ratio=1.0))
    assert _changed_fields(cfg.params, AircraftParams()) == ["crossflow_wake_velocity_ratio"]
    venv = gym.make_vec(NOTE.id, num_envs=2, vectorization_mode="vector_entry_point")
    assert venv.unwrapped.config == cfg
    venv.close()
    # the argument works on any id, by name or by id
    assert gym.make(deploy_env.ENV_ID, variant=NOTE.id).unwrapped.config == cfg


def test_user_arguments_combine_with_the_variants_changes():
    """The variant sets the defaults of the aircraft's fields; the shorthands and a dict of
    fields change them; an AircraftParams is the whole aircraft (replaces the changes)."""

    def params(**kw):
        env = gym.make(NOTE.id, **kw)
        p = env.unwrapped.config.params
        env.close()
        return p

    p = params(stiffness=500.0, configuration="UD")
    assert (p.crossflow_wake_velocity_ratio, p.wing_stiffness, p.configuration) == (1.0, 500, "UD")
    p = params(params={"spring_preload": 1.2}, stiffness="rigid")
    assert (p.crossflow_wake_velocity_ratio, p.spring_preload, p.rigid) == (1.0, 1.2, True)
    assert (
        params(params={"crossflow_wake_velocity_ratio": 0.5}).crossflow_wake_velocity_ratio == 0.5
    )
    assert params(params={"wing_stiffness": 800.0}, stiffness=800.0).wing_stiffness == 800.0
    assert params(params=AircraftParams(spring_preload=1.2)) == AircraftParams(spring_preload=1.2)
    wind = {"sidewind": (-5.0, 5.0)}
    assert gym.make(NOTE.id, wind=wind).unwrapped.config.wind.sidewind == (-5.0, 5.0)
    # the same rules without a variant: a dict of fields on the default aircraft
    assert make_config(params={"spring_preload": 1.2}).params == AircraftParams(spring_preload=1.2)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"params": {"wing_stiffness": 800.0}, "stiffness": 500.0}, r"stiffness=500.0 conflicts"),
        ({"params": {"configuration": "UD"}, "configuration": "LD"}, r"configuration='LD' conf"),
        ({"params": AircraftParams(), "stiffness": 500.0}, r"conflicts with params.wing_stiff"),
        ({"params": {"wake": 1.0}}, r"unknown AircraftParams field\(s\) \['wake'\]"),
        ({"params": {"crossflow_wake_velocity_ratio": 2.0}}, r"crossflow_wake_velocity_ratio"),
        ({"params": "LD"}, r"params must be an AircraftParams or a dict"),
        ({"variant": "Note"}, r"variant must be None or one of \['WingDeploy'"),
        ({"variant": True}, r"variant must be None or one of"),
    ],
)
def test_bad_combinations_are_refused_by_name(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_config(**kwargs)


def test_the_note_model_moves_full_synchronizations_limit():
    """At 17 m/s full synchronization completes in the default model (v* 17.25) and not in the
    note's (16.25): the variant's aircraft reaches the dynamics."""
    scen = [{"seed": seed_base("user"), "wind": [0.0, 17.0, 0.0]}]
    assert evaluate(FixedGamma(120.0), scen)[0]["success"]
    assert not evaluate(FixedGamma(120.0), scen, NOTE_KW)[0]["success"]


# ------------------------------------------------------------------------------ its scenario sets
def test_note_scenario_sets_and_task_arguments():
    fam = FAMILIES["note"]
    assert fam.spec is NOTE and fam.distribution() == DEFAULT_WIND
    assert fam.env_kwargs == NOTE_KW
    assert all(FAMILIES[f].env_kwargs == {} for f in ("random", "strong", "gusty"))
    assert validation_set_for("note-v2") == "validation-note-v2"
    assert env_kwargs_for("note-v2") == env_kwargs_for("validation-note-v2") == NOTE_KW
    assert env_kwargs_for("random-v2") == env_kwargs_for("mine.csv") == {}
    for name in ("note-v2", "validation-note-v2"):
        sset = load_scenarios(name)
        assert len(sset) == 1000 and range_of(sset[0]["seed"]) == name
        lo, hi = SEED_RANGES[name]
        for other, (olo, ohi) in SEED_RANGES.items():
            assert other == name or hi <= olo or ohi <= lo, (name, other)
    # the default distribution's winds, on seeds of their own
    assert load_scenarios("note-v2")[0]["wind"] != load_scenarios("random-v2")[0]["wind"]
    # train.py --variant note trains, validates and compares on the note's aircraft
    assert train_env_kwargs({}, "note")["variant"] == "WingDeployNote"
    assert eval_env_kwargs({}, "note") == NOTE_KW
    hp = {"env_kwargs": {"observation": "avionics"}}
    assert eval_env_kwargs(hp, "note") == NOTE_KW | {"observation": "avionics"}
    assert eval_env_kwargs(hp) == {"observation": "avionics"}


# ------------------------------------------------------------------------------ Fig. 4
FIG4_GAMMAS = [0.0, 30.0, 50.0, 60.0, 70.0, 90.0, 120.0]
FIG4_TOP = 24.0  # m/s, the top of the sidewind grid (every v* of the model lies below it)


def fig4_through_the_environment(env_kwargs: dict) -> dict:
    """v*(gamma) for each of FIG4_GAMMAS at SHORT_DEADLINE and DEADLINE, through the public
    evaluation loop (``FixedGamma``, control every 5 ms; launch 30 m/s, LD, rigid wings): the
    steady sidewinds 0, 0.25, ..., FIG4_TOP, v* the largest below the first that does not
    complete (figures' ``_v_star``); both deadlines from one run to 1.5 s."""
    kw = {"configuration": "LD", "stiffness": "rigid", "launch_speed": 30.0, "deadline": DEADLINE}
    vs = np.arange(0.0, FIG4_TOP + 1e-9, GRID_STEP)
    scen = [{"seed": seed_base("user"), "wind": [0.0, float(v), 0.0]} for v in vs]
    out = {SHORT_DEADLINE: [], DEADLINE: []}
    for g in FIG4_GAMMAS:
        recs = evaluate(FixedGamma(g), scen, {**kw, **env_kwargs})
        ts = np.array([r["completion_time"] if r["success"] else math.inf for r in recs])
        for deadline in out:
            v, capped = _v_star(vs, ts, deadline)
            assert not capped, f"gamma {g}: no failure up to {FIG4_TOP} m/s"
            out[deadline].append(v)
    return out


@pytest.mark.slow
@pytest.mark.parametrize(
    "env_kwargs",
    [
        pytest.param(NOTE_KW, id="note"),
        pytest.param(
            {},
            id="default",
            marks=pytest.mark.xfail(
                strict=True,
                reason="the leeward wake removes the maximum (docs/findings.md, Fig. 4): "
                "v* = 11.75/14.75/16.75/17.0/17.0/17.25/17.25 (0.5 s), "
                "13.5/15.25/16.75/17.0/17.0/17.25/17.25 (1.5 s)",
            ),
        ),
    ],
)
def test_fig4_interior_maximum_through_the_environment(env_kwargs):
    """The note's variant: v*(gamma_best) >= v*(120) + 1 m/s with gamma_best in 50-90 deg, at
    0.5 s and 1.5 s.  Measured: v*(0/30/50/60/70/90/120) = 12.0/15.5/16.0/17.5/17.5/17.0/16.25
    m/s (0.5 s), 13.75/17.5/17.75/18.0/17.75/17.0/16.25 (1.5 s)."""
    fig4 = fig4_through_the_environment(env_kwargs)
    for deadline, v in fig4.items():
        m = interior_maximum(FIG4_GAMMAS, v)
        assert FIG4_BAND_DEG[0] <= m["gamma_best_deg"] <= FIG4_BAND_DEG[1]
        assert m["best_overall_in_band"], f"{deadline} s: v* = {v}"
        assert m["above_full_sync_m_s"] >= FIG4_MARGIN, f"{deadline} s: v* = {v}"
    # the uncoupled limit stays near the note's 13 m/s
    assert abs(fig4[SHORT_DEADLINE][0] - 13.0) <= 2.0


def _gym_episode(gamma: float, sidewind: float) -> dict:
    """One episode of ``gym.make(WingDeployNote-v2)`` under ``FixedGamma``: its final info."""
    env = gym.make(NOTE.id)
    policy = FixedGamma(gamma)
    obs, _ = env.reset(seed=seed_base("user"), options={"wind": [0.0, sidewind, 0.0]})
    done, start = False, True
    while not done:
        action, _ = policy.predict(obs, episode_start=np.array([start]))
        obs, _, terminated, truncated, info = env.step(int(np.asarray(action).reshape(-1)[0]))
        done, start = terminated or truncated, False
    env.close()
    return info


def test_fig4_edge_through_gym_make():
    """The single env made from the id agrees with the evaluation loop at the edge of v*(60):
    17.5 m/s completes within 0.5 s, 17.75 m/s does not."""
    ok, late = _gym_episode(60.0, 17.5), _gym_episode(60.0, 17.75)
    assert ok["success"] and ok["completion_time"] <= SHORT_DEADLINE
    assert not (late["success"] and late["completion_time"] <= SHORT_DEADLINE)


def test_the_benchmark_runs_the_note_sets_on_the_note_model_by_default():
    """``--scenarios note-v2`` without ``--env-kwargs`` plans on the variant's aircraft; an
    explicit ``--env-kwargs`` replaces that; the default sets keep no arguments."""
    from agents.benchmark import cli

    def planned(*extra):
        argv = ["--policies", "fixed:70", *extra, "--json", "/tmp/unused-note-plan.json"]
        args = cli.build_parser().parse_args(argv)
        return cli.plan(args).env_kwargs

    assert planned("--scenarios", "note-v2") == {"variant": "WingDeployNote"}
    assert planned("--scenarios", "note-v2", "--env-kwargs", "{}") == {}
    assert planned("--scenarios", "random-v2") == {}
