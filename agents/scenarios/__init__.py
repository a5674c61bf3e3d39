"""Named, versioned, seeded scenario sets (:mod:`~agents.scenarios.sets`, data in ``data/``),
their seed ranges (:mod:`~agents.scenarios.seeds`, disjoint by construction and by test) and
users' scenario files (:mod:`~agents.scenarios.files`).

A *scenario* is a dict with a ``seed`` and reset options of ``WingDeploy-v2`` (``wind``
(north, east, down) m/s, ``gust``, ``turbulence``, ``launch_speed``, ``air_density``,
``spring_preload``, ``stiffness``), as :func:`agents.evaluation.evaluate` takes it.  Options a
scenario does not pin follow the environment arguments of the run.
"""

from agents.scenarios.files import (
    CSV_COLUMNS,
    check_shipped,
    load_scenarios,
    read_file,
    scenario_set,
    stale_shipped,
    validate_scenarios,
    write_shipped,
)
from agents.scenarios.seeds import (
    SEED_RANGES,
    TRAINING_SEED_LIMIT,
    check_training_seed,
    range_of,
    seed_base,
)
from agents.scenarios.sets import (
    DEFAULT_VALIDATION,
    SCENARIO_SETS,
    STRONG_WIND,
    VALIDATION_FOR,
    ScenarioSet,
    env_kwargs_for,
    generate,
    sampled_scenarios,
    scenario_digest,
    shipped_path,
    validation_set_for,
)

__all__ = [
    "CSV_COLUMNS",
    "DEFAULT_VALIDATION",
    "SCENARIO_SETS",
    "SEED_RANGES",
    "STRONG_WIND",
    "TRAINING_SEED_LIMIT",
    "VALIDATION_FOR",
    "ScenarioSet",
    "check_shipped",
    "check_training_seed",
    "env_kwargs_for",
    "generate",
    "load_scenarios",
    "range_of",
    "read_file",
    "sampled_scenarios",
    "scenario_digest",
    "scenario_set",
    "seed_base",
    "shipped_path",
    "stale_shipped",
    "validate_scenarios",
    "validation_set_for",
    "write_shipped",
]
