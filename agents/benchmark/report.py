"""Writers of a benchmark result: the Markdown table, the summary and per-episode CSVs, the
README block.  Deterministic (no dates): the same results give the same text."""

from __future__ import annotations

import csv
import io
import json
import math

import numpy as np

from agents.benchmark.analysis import METRICS
from agents.benchmark.specs import BenchmarkError
from agents.evaluation import EPISODE_KEYS

README_START = "<!-- benchmark:start -->"
README_END = "<!-- benchmark:end -->"
README_PLACEHOLDER = "<!-- RESULTS -->"
EPISODE_COLUMNS = EPISODE_KEYS  # one list: the per-episode CSV's columns are the record's keys


def clean(x):
    """JSON-safe: nan/inf to None, tuples to lists, numpy scalars to Python."""
    if isinstance(x, dict):
        return {str(k): clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return clean(x.tolist())
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        v = float(x)
        return v if math.isfinite(v) else None
    return x


def _fmt(value, ci=None, digits=3, scale=1.0, sign=False) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    f = f"+.{digits}f" if sign else f".{digits}f"
    text = format(value * scale, f)
    if ci is not None and ci[0] is not None and ci[1] is not None:
        text += f" [{format(ci[0] * scale, f)}, {format(ci[1] * scale, f)}]"
    return text


def markdown_table(results: dict) -> str:
    """The results table (Markdown), deterministic: no dates."""
    sset = results["scenario_set"]
    st = results["statistics"]
    ref = results.get("reference") or {}
    conf = f"{100 * st['confidence']:g} %"
    text = (
        f"Scenario set `{sset['name']}`"
        + (f" v{sset['version']}" if sset.get("version") is not None else "")
        + f", {sset['count']} scenarios (sha256 {sset['sha256'][:12]}); environment "
        f"`{json.dumps(results['env_kwargs'], sort_keys=True)}`."
    )
    if ref:
        val = ref["chosen_on"]
        text += (
            f"  `best-constant` = fixed gamma {ref['gamma_deg']:g} deg: the best mean return of "
            f"the {len(ref['grid'])} gammas {ref['grid'][0]:g}, {ref['grid'][1]:g}, ..., "
            f"{ref['grid'][-1]:g} deg on the validation set `{val['name']}` ({val['count']} "
            f"scenarios, sha256 {val['sha256'][:12]}; ties: the smaller gamma), reported here on "
            "the test set."
        )
    text += (
        f"  Mean [{conf} CI]: success rate Wilson interval, the other metrics percentile "
        f"bootstrap over episodes ({st['reps']} resamples); completion time and lock impulse "
        "over the successful episodes."
    )
    if any(len(p.get("runs", [])) > 1 for p in results["policies"]):
        text += (
            "  Policies with several training seeds (runs): success rate, return and IQM with "
            f"stratified bootstrap CIs over the seeds ({st['backend']}), marked *."
        )
    if ref:
        text += (
            "  Δ return: the per-scenario return difference against `best-constant`, with its "
            "paired bootstrap CI (scenarios, and seeds, resampled); P(improvement): the "
            "probability that the policy's return beats `best-constant`'s on a scenario "
            "(rliable's definition); a policy *wins* only where the Δ interval lies above 0.  "
            "Δ success: the per-scenario success difference, its paired bootstrap CI alike."
        )
    lines = [
        text,
        "",
        "| policy | runs | success rate | completion time (ms) | lock impulse (N m s) | "
        "transmission impulse (N m s) | peak roll (deg) | return | IQM return | "
        "Δ return vs best constant | P(improvement) | verdict | Δ success vs best constant |",
        "|---|---:|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for p in results["policies"]:
        m = p["metrics"]
        runs = len(p.get("runs", [])) or 1
        seeds = p.get("over_seeds") if runs > 1 else None
        paired = p.get("paired")
        if paired:
            d = paired["return_difference"]
            poi = paired["probability_of_improvement"]
            diff_text = _fmt(d["value"], d["ci"], 4, sign=True)
            poi_ci = poi["ci"] if poi["ci"][0] != poi["ci"][1] else None
            poi_text = _fmt(poi["value"], poi_ci, 2)
            verdict = paired["verdict"]
            ds = paired["success_difference"]
            sdiff_text = _fmt(ds["value"], ds["ci"], 4, sign=True)
        else:
            diff_text = poi_text = sdiff_text = "-"
            verdict = "reference" if p["kind"] == "best-constant" else "-"
        if seeds:
            success = _fmt(seeds["success_mean"]["value"], seeds["success_mean"]["ci"], 3) + "*"
            ret = _fmt(seeds["return_mean"]["value"], seeds["return_mean"]["ci"], 3) + "*"
            iqm = _fmt(seeds["return_iqm"]["value"], seeds["return_iqm"]["ci"], 3) + "*"
        else:
            success = _fmt(p["success_rate"]["value"], p["success_rate"]["ci"], 3)
            ret = _fmt(m["return"]["mean"], m["return"]["ci"], 3)
            iqm = _fmt(m["return_iqm"]["value"], m["return_iqm"]["ci"], 3)
        label = f"`{p['label']}`"
        if p["kind"] == "best-constant":
            label += f" ({p['gamma_deg']:g} deg)"
        row = [
            label,
            str(runs),
            success,
            _fmt(m["completion_time"]["mean"], m["completion_time"]["ci"], 0, 1000.0),
            _fmt(m["lock_impulse"]["mean"], m["lock_impulse"]["ci"], 3),
            _fmt(m["transmission_impulse"]["mean"], m["transmission_impulse"]["ci"], 3),
            _fmt(m["peak_roll_deg"]["mean"], m["peak_roll_deg"]["ci"], 1),
            ret,
            iqm,
            diff_text,
            poi_text,
            verdict,
            sdiff_text,
        ]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def summary_csv(results: dict) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    head = ["policy", "kind", "runs", "episodes", "successes", "success_rate", "success_lo"]
    head += ["success_hi"]
    for m in METRICS:
        head += [f"{m}_mean", f"{m}_lo", f"{m}_hi", f"{m}_n"]
    head += ["return_iqm", "return_iqm_lo", "return_iqm_hi", "reference"]
    head += ["return_difference", "return_difference_lo", "return_difference_hi"]
    head += ["poi", "poi_lo", "poi_hi", "verdict"]
    head += ["success_difference", "success_difference_lo", "success_difference_hi"]
    w.writerow(head)
    for p in results["policies"]:
        m = p["metrics"]
        sr = p["success_rate"]
        row = [p["label"], p["kind"], len(p.get("runs", [])) or 1, p["episodes"], p["successes"]]
        row += [sr["value"], *sr["ci"]]
        for k in METRICS:
            row += [m[k]["mean"], *m[k]["ci"], m[k]["n"]]
        row += [m["return_iqm"]["value"], *m["return_iqm"]["ci"]]
        pa = p.get("paired")
        if pa:
            d, poi = pa["return_difference"], pa["probability_of_improvement"]
            row += [pa["over"], d["value"], *d["ci"], poi["value"], *poi["ci"], pa["verdict"]]
            ds = pa["success_difference"]
            row += [ds["value"], *ds["ci"]]
        else:
            row += [""] * 11
        w.writerow(["" if v is None else v for v in row])
    return buf.getvalue()


def episodes_csv(results: dict) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        ["policy", "run", "scenario", "seed", "wind_north", "wind_east", "wind_down"]
        + list(EPISODE_COLUMNS)
    )
    scen = results["scenarios"]
    for p in results["policies"]:
        runs = p.get("runs") or [""]
        for r, recs in enumerate(results["episodes"][p["label"]]):
            for k, rec in enumerate(recs):
                wind = scen[k].get("wind") or ["", "", ""]
                row = [p["label"], runs[r], k, scen[k]["seed"], *wind]
                row += [rec.get(c, "") for c in EPISODE_COLUMNS]
                w.writerow(["" if v is None else v for v in row])
    return buf.getvalue()


def update_readme(text: str, table: str, path: str = "README") -> str:
    """Replace the block between README_START and README_END (or a bare README_PLACEHOLDER
    line, the first time) with the table."""
    if README_START not in text and README_PLACEHOLDER in text:
        text = text.replace(README_PLACEHOLDER, README_START + "\n" + README_END, 1)
    if README_START not in text or README_END not in text:
        raise BenchmarkError(
            f"{path}: no {README_START} ... {README_END} block (or {README_PLACEHOLDER}) to replace"
        )
    head, rest = text.split(README_START, 1)
    _, tail = rest.split(README_END, 1)
    return head + README_START + "\n" + table + README_END + tail
