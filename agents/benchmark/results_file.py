"""Reading a benchmark run's ``--json`` back (``compare``, ``union``, ``plots``), validated.

:func:`read_results` parses the file and checks every field the readers use before any of them
runs, so that a corrupt or unexpected document (wrong types, missing keys, nulls, a deeply nested
document, a policy without its episodes) is one ``ValueError`` that names the file, the field
and what was expected::

    r.json: results.episodes['fixed:0'][0][1].return must be a finite number, got 'a'

The document is ``{"results": {...}, "meta": {...}}`` (:mod:`agents.benchmark.cli`); a bare
``results`` block is accepted too.
"""

from __future__ import annotations

import gzip
import json
import math
import os
import stat
from pathlib import Path

from deploy_env import checks
from deploy_env.files import path_kind

RECORD_OPTIONAL = ("completion_time", "I_B", "I_C", "transmission_impulse", "peak_roll_deg")
"""Per-episode numbers a record may have (a number, or null where not defined); the figures
need them all, and the first three of every success (the metrics of a completed deployment)."""


def _fail(where: str, what: str, value) -> ValueError:
    return ValueError(f"{where} must be {what}, got {_short(value)}")


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _dict(where: str, value, keys=()) -> dict:
    if not isinstance(value, dict):
        raise _fail(where, "an object", value)
    missing = [k for k in keys if k not in value]
    if missing:
        raise ValueError(f"{where} lacks {missing[0]!r} (a benchmark --json has it)")
    return value


def _list(where: str, value, min_len: int = 0) -> list:
    if not isinstance(value, list) or len(value) < min_len:
        raise _fail(where, f"a list of at least {min_len} item(s)", value)
    return value


def _str(where: str, value) -> str:
    if not isinstance(value, str):
        raise _fail(where, "a string", value)
    return value


def _number(where: str, value, optional: bool = False) -> None:
    if value is None and optional:
        return
    if not checks.is_number(value) or not math.isfinite(float(value)):
        raise _fail(where, "a finite number" + (" or null" if optional else ""), value)


def _record(where: str, r, metrics: bool) -> None:
    """An episode's record: return and success; with ``metrics`` every metric of
    :data:`RECORD_OPTIONAL` (the figures')."""
    _dict(where, r, ("return", "success") + (RECORD_OPTIONAL if metrics else ()))
    _number(f"{where}.return", r["return"])
    if not isinstance(r["success"], bool):
        raise _fail(f"{where}.success", "true or false", r["success"])
    for k, key in enumerate(RECORD_OPTIONAL):
        if key in r:  # a success's first three metrics are defined (the figures draw them)
            optional = not (metrics and r["success"] and k < 3)
            _number(f"{where}.{key}", r[key], optional=optional)
    if "gamma" in r:
        _number(f"{where}.gamma", r["gamma"], optional=True)
    if r.get("failure") is not None:
        _str(f"{where}.failure", r["failure"])


SECTIONS = ("scenario_set", "scenarios", "policies", "episodes")
"""The parts of a ``results`` block the readers use: ``compare`` needs the episodes, ``union``
the scenario set, the scenarios and the episodes, ``plots`` all four."""


def _episodes(where: str, episodes, n: int | None, of: str, metrics: bool) -> None:
    """Every run of every label a list of ``n`` records (``of``: what ``n`` counts)."""
    for label, runs in _dict(where, episodes).items():
        w = f"{where}[{label!r}]"
        for i, run in enumerate(_list(w, runs, 1)):
            run = _list(f"{w}[{i}]", run, 1)
            if n is not None and len(run) != n:
                raise ValueError(f"{w}[{i}] has {len(run)} records for the {n} {of}")
            for j, r in enumerate(run):
                _record(f"{w}[{i}][{j}]", r, metrics)


def _scenarios(where: str, scenarios) -> int:
    for k, s in enumerate(_list(where, scenarios, 1)):
        _dict(f"{where}[{k}]", s, ("seed",))
        checks.integer(f"{where}[{k}].seed", s["seed"], 0)
        if s.get("wind") is not None:
            w = _list(f"{where}[{k}].wind", s["wind"], 3)
            if len(w) != 3:
                raise _fail(f"{where}[{k}].wind", "a list of 3 numbers", w)
            for i, x in enumerate(w):
                _number(f"{where}[{k}].wind[{i}]", x)
    return len(scenarios)


def _policies(where: str, policies, episodes: dict) -> None:
    for k, p in enumerate(_list(where, policies, 1)):
        w = f"{where}[{k}]"
        _dict(w, p, ("label", "kind", "success_rate"))
        label = _str(f"{w}.label", p["label"])
        _str(f"{w}.kind", p["kind"])
        if label not in episodes:
            raise ValueError(f"{w}: policy {label!r} has no episodes[{label!r}]")
        if p["kind"] in ("fixed", "best-constant"):
            _number(f"{w}.gamma_deg", p.get("gamma_deg"))
        if p["kind"] == "oracle":  # its gamma per scenario is drawn
            for j, r in enumerate(episodes[label][0]):
                _number(
                    f"{where.rsplit('.', 1)[0]}.episodes[{label!r}][0][{j}].gamma", r.get("gamma")
                )
        rate = _dict(f"{w}.success_rate", p["success_rate"], ("value", "ci"))
        _number(f"{w}.success_rate.value", rate["value"])
        ci = _list(f"{w}.success_rate.ci", rate["ci"], 2)
        for i, c in enumerate(ci[:2]):
            _number(f"{w}.success_rate.ci[{i}]", c, optional=True)


def check_results(res, where: str = "results", needs=SECTIONS) -> dict:
    """``res`` (a ``results`` block) if the sections ``needs`` (of :data:`SECTIONS`) are
    present with every field the readers use, of its type; ValueError naming the field
    otherwise.  Every run of every policy has one record per scenario."""
    _dict(where, res, needs)
    if "scenario_set" in needs:
        sset = _dict(f"{where}.scenario_set", res["scenario_set"], ("sha256",))
        _str(f"{where}.scenario_set.sha256", sset["sha256"])
        if "policies" in needs:  # the figures' titles
            _str(f"{where}.scenario_set.name", sset.get("name"))
    n, of = None, "scenarios"
    if "scenarios" in needs:
        n = _scenarios(f"{where}.scenarios", res["scenarios"])
    elif isinstance(res.get("episodes"), dict):  # every run as long as the first one
        runs = next(iter(res["episodes"].values()), None)
        if isinstance(runs, list) and runs and isinstance(runs[0], list):
            n, of = len(runs[0]), "records of the first run"
    if "episodes" in needs:
        _episodes(f"{where}.episodes", res["episodes"], n, of, "policies" in needs)
    if "policies" in needs:
        _policies(f"{where}.policies", res["policies"], res["episodes"])
    return res


MAX_BYTES = 4 << 30
"""The largest ``--json`` read (4 GiB; the full benchmark's is some tens of MB)."""


def _read_regular_file(p: Path) -> bytes:
    """The bytes of ``p`` if it is a regular file (ValueError naming what it is otherwise: a
    FIFO would block the read for ever, a device never end).  Opened without blocking and
    checked on the open file, so that what is read is what was checked."""
    fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(
                f"{p}: is {path_kind(st.st_mode)}; give a regular file (a benchmark --json)"
            )
        if st.st_size > MAX_BYTES:
            raise ValueError(
                f"{p}: {st.st_size} bytes, more than a benchmark --json ({MAX_BYTES} at most)"
            )
        with os.fdopen(fd, "rb") as f:
            fd = -1
            return f.read()
    finally:
        if fd >= 0:
            os.close(fd)


def read_results(path, needs=SECTIONS) -> dict:
    """The ``results`` of a benchmark run's ``--json`` (gzip-compressed if its name ends in
    ``.gz``), checked (:func:`check_results`); ValueError naming the file (and the field) if it
    is none."""
    p = Path(path)
    try:
        raw = _read_regular_file(p)
        doc = json.loads(gzip.decompress(raw) if p.name.endswith(".gz") else raw)
    except (gzip.BadGzipFile, EOFError) as e:
        raise ValueError(f"{p}: not a gzip-compressed benchmark --json ({e})") from None
    except OSError as e:
        raise ValueError(f"{p}: cannot be read: {e.strerror or e}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"{p}: not a benchmark --json (not valid JSON: {e})") from None
    except RecursionError:
        raise ValueError(f"{p}: not a benchmark --json (nested too deeply)") from None
    if isinstance(doc, dict) and "results" in doc:
        doc, where = doc["results"], "results"
    else:
        where = "document"
    try:
        return check_results(doc, where, needs)
    except ValueError as e:
        raise ValueError(f"{p}: not a benchmark --json: {e}") from None
    except RecursionError:
        raise ValueError(f"{p}: not a benchmark --json (nested too deeply)") from None
