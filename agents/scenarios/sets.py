"""The shipped, named, versioned scenario sets: generated here, JSON copies in ``data/``.

Each set draws its scenarios from a wind distribution with the seeds of its own range
(:mod:`agents.scenarios.seeds`); scenario k has seed ``base + k`` and the wind
``distribution.sample(np.random.default_rng(seed))``, the draw of an environment reset with
that seed.  Test sets and their validation sets (where the best constant gamma is chosen):

* ``random-v2`` / ``validation-random-v2`` (1000 each): the winds of ``WingDeploy-v2`` (the
  default :class:`~deploy_env.wind.distribution.WindDistribution`: backwind +-15, sidewind +-18
  m/s), no gust, no turbulence;
* ``strong-v2`` / ``validation-strong-v2``: the winds of ``WingDeployStrong-v2`` (backwind +-18,
  sidewind +-25 m/s);
* ``gusty-v2`` / ``validation-gusty-v2``: the winds of ``WingDeployGusty-v2`` (the default mean
  winds plus a 1-cosine gust and Dryden turbulence);
* ``note-v2`` / ``validation-note-v2``: the winds of ``WingDeployNote-v2`` (the default
  distribution's, on seeds of their own), to be run on that variant's aircraft: the
  environment arguments ``Family.env_kwargs`` (``{"variant": "WingDeployNote"}``, which the
  benchmark takes by default for them, :func:`env_kwargs_for`);
* ``sidewind-sweep`` (v1, 41): steady sidewind (0, s, 0), s = 0, 0.5, ..., 20 m/s; its
  validation set is ``validation-random-v2``.

Each family's distribution is the registered variant's (:mod:`deploy_env.envs.variants`): one
declaration.  A scenario pins the winds only: a variant's parameter changes are environment
arguments of the run (:attr:`Family.env_kwargs`), which ``train.py --variant`` and the headroom
tables pass.  The v1 sets (the narrower v1 default winds) are retired with their seed ranges.

``python -m agents.scenarios --write`` regenerates every JSON copy (one command, e.g. after a
change of the wind sampling; bump the version in ``FAMILIES`` when the numbers change);
``--check`` compares them with the generator.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from agents.scenarios.seeds import seed_base, seeds
from deploy_env.envs.variants import (  # noqa: F401  (STRONG_WIND re-exported)
    STRONG_WIND,
    VARIANTS,
    variant_kwargs,
)
from deploy_env.wind.distribution import WindDistribution

FORMAT = "deploy-env-scenarios"
FORMAT_VERSION = 1
DATA_DIR = Path(__file__).resolve().parent / "data"
SET_SIZE = 1000


@dataclass(frozen=True)
class ScenarioSet:
    """A list of scenarios with its name, version and origin."""

    name: str
    version: int | None
    description: str
    scenarios: list = field(repr=False)
    source: str = "generator"

    def __len__(self) -> int:
        return len(self.scenarios)

    @property
    def digest(self) -> str:
        return scenario_digest(self.scenarios)

    def to_json(self) -> dict:
        return {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "name": self.name,
            "version": self.version,
            "description": self.description,
            "seed_base": self.scenarios[0]["seed"] if self.scenarios else None,
            "count": len(self.scenarios),
            "sha256": self.digest,
            "scenarios": self.scenarios,
        }


def scenario_digest(scenarios) -> str:
    """sha256 of the canonical JSON of a scenario list (what a result file records)."""
    text = json.dumps(scenarios, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def plain(value):
    """JSON types: arrays to lists, numpy scalars to Python numbers."""
    if isinstance(value, np.ndarray):
        return [float(v) for v in value.tolist()]
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.floating | np.integer):
        return value.item()
    return value


def scenarios_on_seeds(distribution: WindDistribution, seed_list) -> list[dict]:
    """The scenario of ``distribution`` on each seed of ``seed_list`` (JSON types)."""
    out = []
    for seed in seed_list:
        s = distribution.sample(np.random.default_rng(seed))
        out.append(
            {
                "seed": seed,
                "wind": plain(s["wind"]),
                "gust": plain(s["gust"]),
                "turbulence": plain(s["turbulence"]),
            }
        )
    return out


def sampled_scenarios(distribution: WindDistribution, seed_range: str, count: int) -> list[dict]:
    """The first ``count`` scenarios of ``distribution`` on the seeds of ``seed_range``."""
    return scenarios_on_seeds(distribution, seeds(seed_range, count))


@dataclass(frozen=True)
class Family:
    """A registered task variant's winds, shipped as a test set and a validation set."""

    variant: str  # its key in deploy_env.envs.variants.VARIANTS
    version: int = 2

    @property
    def spec(self):
        """The registered variant (:class:`deploy_env.envs.variants.Variant`): id, winds, text."""
        return VARIANTS[self.variant]

    def distribution(self) -> WindDistribution:
        return self.spec.wind

    @property
    def text(self) -> str:
        return self.spec.text

    @property
    def env_kwargs(self) -> dict:
        """The environment arguments of the variant's task besides its winds (which the
        scenarios pin): ``{"variant": name}`` for a variant that changes parameters (the note's),
        none for the others."""
        return {k: v for k, v in variant_kwargs(self.spec).items() if k != "wind"}


FAMILIES = {
    "random": Family("WingDeploy"),
    "strong": Family("WingDeployStrong"),
    "gusty": Family("WingDeployGusty"),
    "note": Family("WingDeployNote"),
}
SWEEP_VERSION = 1


def family_set_name(family: str, validation: bool = False) -> str:
    """The name of a family's test set (``random-v2``) or validation set
    (``validation-random-v2``)."""
    return f"{'validation-' if validation else ''}{family}-v{FAMILIES[family].version}"


def _family_set(family: str, validation: bool) -> ScenarioSet:
    f = FAMILIES[family]
    name = family_set_name(family, validation)
    role = "validation set (choose here)" if validation else "test set (report here)"
    scen = sampled_scenarios(f.distribution(), name, SET_SIZE)
    text = f"{SET_SIZE} scenarios, {role}: {f.text}; seeds {seed_base(name)} + k"
    return ScenarioSet(name, f.version, text, scen)


def _sidewind_sweep() -> ScenarioSet:
    base = seed_base("sidewind-sweep")
    scenarios = [
        {"seed": base + k, "wind": [0.0, 0.5 * k, 0.0], "gust": None, "turbulence": None}
        for k in range(41)
    ]
    return ScenarioSet(
        "sidewind-sweep",
        SWEEP_VERSION,
        "steady sidewind (0, s, 0) m/s, s = 0, 0.5, ..., 20; no head/backwind, gust, turbulence; "
        f"seeds {base} + k",
        scenarios,
    )


GENERATORS: dict[str, Callable[[], ScenarioSet]] = {"sidewind-sweep": _sidewind_sweep}
VALIDATION_FOR: dict[str, str] = {"sidewind-sweep": "validation-random-v2"}
for _fam in FAMILIES:
    _test, _val = family_set_name(_fam), family_set_name(_fam, True)
    GENERATORS[_test] = lambda fam=_fam: _family_set(fam, False)
    GENERATORS[_val] = lambda fam=_fam: _family_set(fam, True)
    VALIDATION_FOR[_test] = _val
ALIASES = {f"sidewind-sweep-v{SWEEP_VERSION}": "sidewind-sweep"}
SCENARIO_SETS = tuple(GENERATORS)
DEFAULT_VALIDATION = "validation-random-v2"
"""The validation set of a scenario set that has none of its own (a user file): the default
wind distribution's."""


def env_kwargs_for(name: str) -> dict:
    """The environment arguments a shipped set is meant to run under: its variant's parameter
    changes (``{"variant": "WingDeployNote"}`` for ``note-v2`` and ``validation-note-v2``),
    none for the others and for a user's file."""
    key = ALIASES.get(name, name)
    for fam in FAMILIES:
        if key in (family_set_name(fam), family_set_name(fam, True)):
            return dict(FAMILIES[fam].env_kwargs)
    return {}


def validation_set_for(name: str) -> str:
    """The validation set paired with the test set ``name`` (the default one for others)."""
    return VALIDATION_FOR.get(ALIASES.get(name, name), DEFAULT_VALIDATION)


def generate(name: str) -> ScenarioSet:
    """The shipped set ``name``, generated afresh (deterministic)."""
    key = ALIASES.get(name, name)
    if key not in GENERATORS:
        raise ValueError(f"unknown scenario set {name!r}; known: {list(SCENARIO_SETS)}")
    return GENERATORS[key]()


def shipped_path(name: str) -> Path:
    return DATA_DIR / f"{ALIASES.get(name, name)}.json"


def dump_set(data: dict) -> str:
    """JSON with one scenario per line (diff-friendly)."""
    head = {k: v for k, v in data.items() if k != "scenarios"}
    lines = [f"  {json.dumps(k)}: {json.dumps(v, allow_nan=False)}," for k, v in head.items()]
    rows = [json.dumps(s, allow_nan=False) for s in data["scenarios"]]
    body = ",\n".join(f"    {r}" for r in rows)
    return "{\n" + "\n".join(lines) + '\n  "scenarios": [\n' + body + "\n  ]\n}\n"
