"""Scenario files: the shipped JSON copies and users' CSV / JSON files, validated.

* JSON: a list of scenario dicts, or ``{"scenarios": [...]}`` (the shipped format).  ``seed``
  is optional (default: the ``user`` seed range's base + index); ``name`` is allowed as a label.
* CSV: one scenario per row, a header naming some of the columns ``CSV_COLUMNS``, each once
  (units: m/s, m, kg/m^3, N m, N m/rad).  An empty cell leaves that option to the environment;
  the gust needs all of its five columns, the turbulence at least ``turbulence_w20``.  A blank
  row, a row with more cells than the header, a repeated column or text in a numeric cell is
  refused with its line number.
* Two scenarios that are one (the same seed, wind and options) are refused: a copy would be
  counted as another deployment.

Numbers go through :mod:`deploy_env.checks` (a string or a bool in a JSON file is not a number)
and the environment's own option validation.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from agents.scenarios.seeds import seed_base
from agents.scenarios.sets import (
    ALIASES,
    GENERATORS,
    SCENARIO_SETS,
    ScenarioSet,
    dump_set,
    generate,
    plain,
    shipped_path,
)
from deploy_env import checks
from deploy_env.envs.batch import make_config, validate_options
from deploy_env.files import atomic_write

CSV_COLUMNS = (
    "name",
    "seed",
    "wind_north",
    "wind_east",
    "wind_down",
    "launch_speed",
    "air_density",
    "spring_preload",
    "stiffness",
    "gust_peak_north",
    "gust_peak_east",
    "gust_peak_down",
    "gust_start",
    "gust_half_length",
    "turbulence_w20",
    "turbulence_altitude",
)
_GUST_COLUMNS = CSV_COLUMNS[9:14]
_SCALAR_COLUMNS = ("launch_speed", "air_density", "spring_preload", "stiffness")
USER_SEED_BASE = seed_base("user")


def _numbers_only(value, name: str) -> None:
    """Every leaf of a scenario option is a number or None (deploy_env.checks: a string or a
    bool is not a number), before the environment's own range checks."""
    if value is None:
        return
    if isinstance(value, dict):
        for k, v in value.items():
            _numbers_only(v, f"{name}[{k!r}]")
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            _numbers_only(v, f"{name}[{i}]")
    else:
        checks.number(name, value)


def validate_scenarios(scenarios: list, where: str) -> list:
    """Each scenario checked (seed an integer >= 0, options valid for the environment)."""
    rigid = make_config()
    elastic = make_config(stiffness=1000.0)
    out = []
    for k, s in enumerate(scenarios):
        if not isinstance(s, dict):
            raise ValueError(f"{where}: scenario {k} must be a dict, got {type(s).__name__}")
        s = dict(s)
        if s.get("seed") is None:
            s["seed"] = USER_SEED_BASE + k
        try:
            s["seed"] = checks.integer(f"scenario {k}: seed", s["seed"], 0)
        except ValueError as e:
            raise ValueError(f"{where}: {e}") from None
        if "name" in s and not isinstance(s["name"], str):
            raise ValueError(f"{where}: scenario {k}: name must be a string, got {s['name']!r}")
        opts = {kk: v for kk, v in s.items() if kk not in ("seed", "name")}
        try:
            for kk, v in opts.items():
                _numbers_only(v, kk)
            validate_options(opts, elastic if "stiffness" in opts else rigid)
        except (TypeError, ValueError) as e:
            raise ValueError(f"{where}: scenario {k}: {e}") from None
        out.append(plain(s))
    if not out:
        raise ValueError(f"{where}: no scenarios")
    _no_duplicates(out, where)
    return out


def _no_duplicates(scenarios: list, where: str) -> None:
    """ValueError if two scenarios are one (the same seed and options, the label aside): a
    copy would count one deployment twice and narrow every interval."""
    first: dict[str, int] = {}
    for k, s in enumerate(scenarios):
        key = json.dumps({kk: v for kk, v in s.items() if kk != "name"}, sort_keys=True)
        if key in first:
            raise ValueError(
                f"{where}: scenario {k} repeats scenario {first[key]} (seed {s['seed']}, the same "
                "wind and options): each scenario must be given once"
            )
        first[key] = k


def _number(text: str, column: str, line: int, where: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ValueError(
            f"{where}: line {line}: column {column} must be a number, got {text!r}"
        ) from None
    if not math.isfinite(v):
        raise ValueError(f"{where}: line {line}: column {column} must be finite, got {text!r}")
    return v


def _csv_rows(path: Path) -> tuple[list[str], list[tuple[int, dict]]]:
    where = str(path)
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except UnicodeDecodeError as e:
        raise ValueError(f"{where}: not a text (UTF-8) CSV file: {e}") from None
    except csv.Error as e:
        raise ValueError(f"{where}: not a valid CSV file: {e}") from None
    if not rows or not any(c.strip() for c in rows[0]):
        raise ValueError(
            f"{where}: line 1: empty header (a header row naming the columns is needed)"
        )
    header = [h.strip() for h in rows[0]]
    if "" in header:
        raise ValueError(f"{where}: line 1: header column {header.index('') + 1} is empty")
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        raise ValueError(f"{where}: line 1: column(s) {dup} given more than once")
    unknown = sorted(set(header) - set(CSV_COLUMNS))
    if unknown:
        raise ValueError(f"{where}: unknown column(s) {unknown}; known: {list(CSV_COLUMNS)}")
    body = []
    for i, r in enumerate(rows[1:]):
        line = i + 2
        if not any(c.strip() for c in r):
            raise ValueError(f"{where}: line {line}: blank row (remove it)")
        if len(r) > len(header):
            raise ValueError(
                f"{where}: line {line}: {len(r)} cells, more than the header's {len(header)}"
            )
        cells = [c.strip() for c in r] + [""] * (len(header) - len(r))
        body.append((line, dict(zip(header, cells, strict=True))))
    return header, body


def from_csv(path: Path) -> list:
    """The scenarios of a CSV file (not yet validated against the environment)."""
    where = str(path)
    _, rows = _csv_rows(path)
    scenarios = []
    for line, r in rows:
        s: dict = {}
        cell = {k: v for k, v in r.items() if v != ""}
        if "name" in cell:
            s["name"] = cell["name"]
        if "seed" in cell:
            try:
                s["seed"] = int(cell["seed"])
            except ValueError:
                raise ValueError(
                    f"{where}: line {line}: seed must be an integer, got {cell['seed']!r}"
                ) from None
        wind = [cell.get(c) for c in ("wind_north", "wind_east", "wind_down")]
        if any(w is not None for w in wind):
            cols = ("wind_north", "wind_east", "wind_down")
            s["wind"] = [
                0.0 if w is None else _number(w, c, line, where)
                for w, c in zip(wind, cols, strict=True)
            ]
        for c in _SCALAR_COLUMNS:
            if c in cell:
                s[c] = _number(cell[c], c, line, where)
        gust = [cell.get(c) for c in _GUST_COLUMNS]
        if any(g is not None for g in gust):
            if any(g is None for g in gust):
                raise ValueError(f"{where}: line {line}: a gust needs all of {list(_GUST_COLUMNS)}")
            g = [_number(v, c, line, where) for v, c in zip(gust, _GUST_COLUMNS, strict=True)]
            s["gust"] = {"peak": g[:3], "start": g[3], "half_length": g[4]}
        if "turbulence_w20" in cell:
            t = {"w20": _number(cell["turbulence_w20"], "turbulence_w20", line, where)}
            if "turbulence_altitude" in cell:
                t["altitude"] = _number(
                    cell["turbulence_altitude"], "turbulence_altitude", line, where
                )
            s["turbulence"] = t
        elif "turbulence_altitude" in cell:
            raise ValueError(f"{where}: line {line}: turbulence_altitude without turbulence_w20")
        scenarios.append(s)
    return scenarios


def read_json(path: Path):
    try:
        return json.loads(path.read_text())
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not a text (UTF-8) file: {e}") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON: {e}") from None


def read_file(path: str | Path) -> ScenarioSet:
    """A scenario set from a user's (or a shipped) CSV or JSON file, validated."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"scenario file {p} not found")
    if p.suffix.lower() == ".csv":
        scenarios = validate_scenarios(from_csv(p), str(p))
        return ScenarioSet(p.stem, None, f"scenarios from {p.name}", scenarios, str(p))
    if p.suffix.lower() != ".json":
        raise ValueError(f"scenario file {p} must end in .csv or .json")
    data = read_json(p)
    if isinstance(data, dict):
        if not isinstance(data.get("scenarios"), list):
            raise ValueError(f"{p}: a JSON object must hold a 'scenarios' list")
        version = data.get("version")
        return ScenarioSet(
            str(data.get("name", p.stem)),
            version if isinstance(version, int) and not isinstance(version, bool) else None,
            str(data.get("description", f"scenarios from {p.name}")),
            validate_scenarios(data["scenarios"], str(p)),
            str(p),
        )
    if isinstance(data, list):
        return ScenarioSet(
            p.stem, None, f"scenarios from {p.name}", validate_scenarios(data, str(p)), str(p)
        )
    raise ValueError(f"{p}: JSON must be a list of scenarios or an object with 'scenarios'")


def scenario_set(name_or_path: str | Path) -> ScenarioSet:
    """A shipped set by name (generated in code) or a file (``.csv`` / ``.json``)."""
    key = str(name_or_path)
    if key in GENERATORS or key in ALIASES:
        return generate(key)
    p = Path(key)
    if p.suffix.lower() in (".csv", ".json") or p.exists():
        return read_file(p)
    raise ValueError(
        f"unknown scenario set {key!r}: not one of {list(SCENARIO_SETS)} and not a .csv/.json file"
    )


def load_scenarios(name_or_path: str | Path) -> list[dict]:
    """The scenarios of a shipped set (by name) or of a CSV/JSON file: dicts with ``seed``
    and reset options, in order."""
    return scenario_set(name_or_path).scenarios


def write_shipped(names=SCENARIO_SETS) -> list[Path]:
    """(Re)write the JSON copies of the shipped sets (atomically)."""
    out = []
    for name in names:
        out.append(atomic_write(shipped_path(name), dump_set(generate(name).to_json())))
    return out


def stale_shipped(names=SCENARIO_SETS) -> list[str]:
    """Names whose JSON copy is missing or differs from the generator."""
    bad = []
    for name in names:
        path = shipped_path(name)
        if not path.is_file() or read_json(path) != generate(name).to_json():
            bad.append(name)
    return bad


check_shipped = stale_shipped  # the old name
