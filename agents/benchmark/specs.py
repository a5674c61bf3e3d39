"""Policy kinds of the benchmark, in a registry: a new kind is one class with :func:`register`.

A kind turns a command-line token into :class:`PolicySpec` s (``parse``), a spec into the
picklable worker descriptions of its training seeds (``worker_specs``), and a worker
description plus scenarios into episode records (``run``, in any process).  Kinds:

* ``fixed:G1,G2,...``: one FixedGamma per gamma (deg) -- optional extra rows;
* ``best-constant`` (always benchmarked, the reference): the best constant gamma of the 1-deg
  grid, chosen on the validation set paired with the scenario set, run as a FixedGamma;
* ``oracle[:STEP]``: the best gamma per scenario on a STEP grid (knows the scenario);
* ``release:FILE[,FILE...]``: release-option policies (:mod:`agents.policies.release_option`,
  one JSON file per training seed, a glob allowed);
* ``ALGO:RUN_DIR[,RUN_DIR...]`` (ALGO in :data:`agents.policies.learned.ALGOS`, or
  ``learned``: the algorithm of each run's config.json), RUN_DIR a glob allowed: one training
  seed per run directory; ``pretrained:NAME`` (a glob allowed) for the policies shipped with
  the package (:mod:`agents.pretrained`), e.g. ``ppo:pretrained:ppo/seed*``.
"""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass, field
from pathlib import Path

from agents.evaluation import evaluate
from agents.policies.fixed_gamma import FixedGamma, check_gamma, gamma_grid
from agents.policies.search.oracle import CONSTANT_STEP_DEG, evaluate_oracle, gamma_sweep
from deploy_env.envs.observation import observation_sets_by_size

RUN_CONFIG = "config.json"
"""The file of a run directory (train.py's, a distilled student's) that marks it a run; the
model of ``RUN/best`` reads its algorithm from ``RUN/config.json`` too."""


class BenchmarkError(ValueError):
    """Bad input, reported before any work starts."""


@dataclass(frozen=True)
class PolicySpec:
    """One benchmarked policy; ``runs`` are its training-seed run directories (learned)."""

    label: str
    kind: str
    params: dict = field(default_factory=dict, compare=False)
    runs: tuple[str, ...] = ()
    env_kwargs: dict = field(default_factory=dict, compare=False)

    @property
    def impl(self) -> PolicyKind:
        return KINDS[self.kind]

    @property
    def gamma(self) -> float | None:
        return self.params.get("gamma")

    def worker_specs(self) -> list[dict]:
        return self.impl.worker_specs(self)

    def describe(self) -> dict:
        return {"label": self.label, "kind": self.kind, **self.impl.describe(self)}

    def episodes_per_scenario(self) -> int:
        return self.impl.episodes_per_scenario(self)


class PolicyKind:
    """The interface of a kind (override what differs)."""

    name = ""
    prefixes: tuple[str, ...] = ()

    def parse(self, prefix: str, arg: str | None, token: str, options: dict) -> list[PolicySpec]:
        """Specs from ``prefix:arg`` (``arg`` None without a colon); ``options``: the command
        line's defaults (``oracle_step``)."""
        raise BenchmarkError(f"policy {token!r}: {self.name} is not given on the command line")

    def worker_specs(self, spec: PolicySpec) -> list[dict]:
        return [{"kind": self.name, **spec.params}]

    def describe(self, spec: PolicySpec) -> dict:
        return dict(spec.params)

    def episodes_per_scenario(self, spec: PolicySpec) -> int:
        return 1

    def env_kwargs(self, spec: PolicySpec, env_kwargs: dict) -> dict:
        """The environment's kwargs this policy runs in (the benchmark's, unless the kind fixes
        some from the policy itself)."""
        return env_kwargs

    def run(self, worker: dict, scenarios: list, env_kwargs: dict, slots: int) -> list[dict]:
        raise NotImplementedError


KINDS: dict[str, PolicyKind] = {}


def register(cls: type[PolicyKind]) -> type[PolicyKind]:
    """Add a kind to the registry (a class decorator)."""
    KINDS[cls.name] = cls()
    return cls


def _gamma_text(text: str, token: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise BenchmarkError(
            f"policy {token!r}: gamma_deg must be a number in [0, 180] deg, got {text!r}"
        ) from None
    try:
        return check_gamma(value)
    except ValueError as e:
        raise BenchmarkError(f"policy {token!r}: {e}") from None


@register
class Fixed(PolicyKind):
    name = "fixed"
    prefixes = ("fixed",)

    def parse(self, prefix, arg, token, options):
        if not arg:
            raise BenchmarkError(f"policy {token!r}: give the gammas, e.g. fixed:0,30,60")
        out = []
        for g in arg.split(","):
            gamma = _gamma_text(g, token)
            out.append(PolicySpec(f"fixed:{gamma:g}", self.name, {"gamma": gamma}))
        return out

    def describe(self, spec):
        return {"gamma_deg": spec.params["gamma"]}

    def run(self, worker, scenarios, env_kwargs, slots):
        return evaluate(FixedGamma(worker["gamma"]), scenarios, env_kwargs, slots=slots)


BEST_LABEL = "best-constant"


@register
class BestConstant(Fixed):
    """The reference row: its gamma is chosen on the validation set before the test run."""

    name = "best-constant"
    prefixes = ()

    def describe(self, spec):
        return {"gamma_deg": spec.params.get("gamma"), "chosen_on": spec.params.get("chosen_on")}

    def worker_specs(self, spec):
        return [{"kind": self.name, "gamma": spec.params["gamma"]}]


def best_constant_spec(gamma: float, chosen_on: dict) -> PolicySpec:
    return PolicySpec(
        BEST_LABEL, BestConstant.name, {"gamma": float(gamma), "chosen_on": chosen_on}
    )


@register
class Sweep(PolicyKind):
    """Every scenario under every gamma of a grid (the validation phase; not a row)."""

    name = "sweep"

    def episodes_per_scenario(self, spec):
        return len(gamma_grid(spec.params.get("step", CONSTANT_STEP_DEG)))

    def run(self, worker, scenarios, env_kwargs, slots):
        grid, table = gamma_sweep(scenarios, env_kwargs, step_deg=worker["step"], slots=slots)
        # scenario-major: shards concatenate in scenario order
        return [table[j][k] for k in range(len(scenarios)) for j in range(len(grid))]


@register
class Oracle(PolicyKind):
    name = "oracle"
    prefixes = ("oracle",)

    def parse(self, prefix, arg, token, options):
        if arg is None:
            step, label = float(options.get("oracle_step", 1.0)), "oracle"
        else:
            try:
                step = float(arg)
            except ValueError:
                raise BenchmarkError(
                    f"policy {token!r}: oracle step must be a number in (0, 120] deg, got {arg!r}"
                ) from None
            label = f"oracle:{step:g}"
        try:
            gamma_grid(step)
        except ValueError as e:
            raise BenchmarkError(f"policy {token!r}: oracle step: {e}") from None
        return [PolicySpec(label, self.name, {"step": step})]

    def describe(self, spec):
        return {"step_deg": spec.params["step"]}

    def episodes_per_scenario(self, spec):
        return len(gamma_grid(spec.params["step"]))

    def run(self, worker, scenarios, env_kwargs, slots):
        return evaluate_oracle(scenarios, env_kwargs, step_deg=worker["step"], slots=slots)


def _expand_runs(label: str, text: str) -> tuple[str, ...]:
    runs: list[str] = []
    for pattern in (p for p in text.split(",") if p):
        if pattern.startswith("pretrained:"):
            from agents import pretrained

            try:
                runs += [str(d) for d in pretrained.resolve(pattern)]
            except FileNotFoundError as e:
                raise BenchmarkError(f"policy {label!r}: {e}") from None
        elif glob.has_magic(pattern):
            matches = sorted(glob.glob(pattern))
            if not matches:
                raise BenchmarkError(f"policy {label!r}: no run directory matches {pattern!r}")
            runs += matches
        elif not os.path.exists(pattern):
            raise BenchmarkError(f"policy {label!r}: run directory {pattern!r} not found")
        else:
            runs.append(pattern)
    if not runs:
        raise BenchmarkError(f"policy {label!r}: no run directory given (ALGO:RUN_DIR)")
    return tuple(runs)


_POLICY_CACHE: dict = {}  # (kind, file) -> the loaded policy, once per worker process
THREADS = {"limited": False}


def _cached_policy(key: tuple, load):
    """The policy of ``key``, loaded by ``load()`` the first time a worker needs it (a
    benchmark hands each worker several shards of the same policy)."""
    if key not in _POLICY_CACHE:
        _POLICY_CACHE[key] = load()
    return _POLICY_CACHE[key]


@register
class Learned(PolicyKind):
    name = "learned"

    @property
    def prefixes(self):
        from agents.policies.learned import ALGOS, ALIASES

        return ("learned", *ALGOS, *ALIASES)

    def parse(self, prefix, arg, token, options):
        from agents.policies.learned import ALIASES

        if not arg:
            raise BenchmarkError(f"policy {token!r}: give the run directory, {prefix}:RUN_DIR")
        algo = None if prefix == "learned" else ALIASES.get(prefix, prefix)
        return [PolicySpec(token, self.name, {"algo": algo}, runs=_expand_runs(token, arg))]

    def worker_specs(self, spec):
        return [{"kind": self.name, "algo": spec.params["algo"], "run_dir": r} for r in spec.runs]

    def describe(self, spec):
        return {
            "algo": spec.params["algo"],
            "runs": list(spec.runs),
            "observation": spec.env_kwargs.get("observation", "sensors"),
        }

    def env_kwargs(self, spec, env_kwargs):
        return spec.env_kwargs  # the benchmark's, with the models' observation (prepare_learned)

    def run(self, worker, scenarios, env_kwargs, slots):
        def load():
            from agents.policies.learned import load_policy

            if THREADS["limited"]:
                import torch

                torch.set_num_threads(1)
            return load_policy(worker["run_dir"], algo=worker["algo"])

        policy = _cached_policy((self.name, worker["algo"], worker["run_dir"]), load)
        return evaluate(policy, scenarios, env_kwargs, slots=slots)


@register
class Release(PolicyKind):
    """A release-option policy (a learned choice of gamma, released on angle) per file."""

    name = "release"
    prefixes = ("release",)

    def parse(self, prefix, arg, token, options):
        if not arg:
            raise BenchmarkError(f"policy {token!r}: give the policy file(s), release:FILE")
        return [PolicySpec(token, self.name, {}, runs=_expand_runs(token, arg))]

    def worker_specs(self, spec):
        return [{"kind": self.name, "path": r} for r in spec.runs]

    def describe(self, spec):
        return {"runs": list(spec.runs)}

    def run(self, worker, scenarios, env_kwargs, slots):
        from agents.policies.release_option import ReleaseOption

        def load():
            try:
                return ReleaseOption.load(worker["path"])
            except (OSError, ValueError, KeyError) as e:
                raise BenchmarkError(f"release policy {worker['path']}: {e}") from None

        policy = _cached_policy((self.name, worker["path"]), load)
        policy.reset()  # its latched per-slot state starts afresh (evaluate marks starts too)
        by_dim = observation_sets_by_size()
        if policy.obs_dim not in by_dim:
            raise BenchmarkError(
                f"release policy {worker['path']}: obs_dim {policy.obs_dim} is no observation set "
                f"of the env ({by_dim})"
            )
        env_kwargs = {**env_kwargs, "observation": by_dim[policy.obs_dim]}
        return evaluate(policy, scenarios, env_kwargs, slots=slots)


def _kind_of(prefix: str) -> PolicyKind | None:
    for kind in KINDS.values():
        if prefix in kind.prefixes:
            return kind
    return None


def parse_policies(tokens, oracle_step: float = 1.0) -> list[PolicySpec]:
    """Policy specs from the command line (see the module docstring); BenchmarkError if bad."""
    options = {"oracle_step": oracle_step}
    out: list[PolicySpec] = []
    for token in tokens:
        token = str(token).strip()
        prefix, sep, arg = token.partition(":")
        kind = _kind_of(prefix.lower())
        if kind is None:
            known = sorted({p for k in KINDS.values() for p in k.prefixes})
            raise BenchmarkError(
                f"unknown policy spec {token!r}: expected fixed:G1,G2,..., oracle[:STEP] or "
                f"ALGO:RUN_DIR; known prefixes {known}"
            )
        out += kind.parse(prefix.lower(), arg if sep else None, token, options)
    labels = [p.label for p in out]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise BenchmarkError(f"policy listed twice: {dup}")
    seen: dict = {}
    for p in out:  # one policy under two labels (oracle, oracle:1 at --oracle-step 1)
        if not p.runs:
            key = (p.kind, tuple(sorted(p.params.items())))
            if key in seen:
                raise BenchmarkError(
                    f"policy listed twice: {seen[key]!r} and {p.label!r} are the same "
                    f"{p.kind} policy ({', '.join(f'{k} {v:g}' for k, v in key[1])}); "
                    "give it once"
                )
            seen[key] = p.label
    runs = [os.path.realpath(r) for p in out for r in p.runs]
    twice = sorted({r for r in runs if runs.count(r) > 1})
    if twice:
        raise BenchmarkError(f"run directory given twice: {twice} (each run is one seed)")
    if not out:
        raise BenchmarkError("no policy given (--policies)")
    return out


def run_root(path) -> str:
    """The run directory a learned policy's path belongs to: the nearest of the path (its
    directory for a model ``.zip``), its parent and grandparent that holds the run's
    ``config.json`` (``RUN/best``, ``RUN/checkpoints/step_N`` -> ``RUN``), else the path's
    directory itself.  Every file of it is an input that no output may replace."""
    p = Path(path)
    d = p.parent if p.suffix == ".zip" and not p.is_dir() else p
    for anc in (d, d.parent, d.parent.parent):
        if (anc / RUN_CONFIG).is_file():
            return str(anc)
    return str(d)


def input_paths(policies) -> list[tuple[str, str]]:
    """``(what, path)`` of what the policies read: every run (file or directory) and, for a
    learned policy, the whole run directory it belongs to (:func:`run_root`)."""
    out = []
    for p in policies:
        for r in p.runs:
            out.append((f"--policies {p.label}", r))
            if p.kind == Learned.name and not str(r).startswith("pretrained:"):
                root = run_root(r)
                if os.path.realpath(root) != os.path.realpath(r):
                    out.append((f"--policies {p.label} (its run directory)", root))
    return out


def prepare_learned(policies: list[PolicySpec], env_kwargs: dict) -> list[PolicySpec]:
    """Load every learned run once (missing / corrupt models, a run of another algorithm than
    its spec names fail here, before any work) and fix its observation setting from the
    model's observation shape."""
    from agents.policies.learned import canonical_algo, load_policy, saved_algo

    by_dim = observation_sets_by_size()
    out = []
    for p in policies:
        if p.kind != Learned.name:
            out.append(p)
            continue
        observations = set()
        for run in p.runs:
            try:
                saved = saved_algo(run)
                if saved is not None and p.params["algo"] is not None:
                    if canonical_algo(saved) != p.params["algo"]:
                        raise BenchmarkError(
                            f"policy {p.label!r}: {run} is a {canonical_algo(saved)} run (its "
                            f"config.json), not {p.params['algo']}; give {saved}:{run} or "
                            f"learned:{run}"
                        )
                pol = load_policy(run, algo=p.params["algo"])
            except BenchmarkError:
                raise
            except (OSError, ValueError) as e:
                raise BenchmarkError(f"policy {p.label!r}: {run}: {e}") from None
            dim = pol.observation_shape[0] if len(pol.observation_shape) == 1 else None
            if dim not in by_dim:
                raise BenchmarkError(
                    f"policy {p.label!r}: {run}: the model takes observations of shape "
                    f"{pol.observation_shape}, not a WingDeploy-v2 observation "
                    f"({', '.join(f'{d} ({o})' for d, o in by_dim.items())})"
                )
            observations.add(by_dim[dim])
        if len(observations) > 1:
            raise BenchmarkError(f"policy {p.label!r}: runs take different observations")
        obs = observations.pop()
        given = env_kwargs.get("observation")
        if given is not None and given != obs:
            raise BenchmarkError(
                f"policy {p.label!r}: the models take {obs!r} observations, --env-kwargs says "
                f"observation={given!r}"
            )
        out.append(
            PolicySpec(p.label, p.kind, p.params, p.runs, {**env_kwargs, "observation": obs})
        )
    return out
