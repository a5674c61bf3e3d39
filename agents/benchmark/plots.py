"""Figures of a benchmark result (the ``"results"`` block of the benchmark's JSON).

* ``success_vs_sidewind.png``: success rate against the sidewind (east component of the mean
  wind) per policy; one point per sidewind for a sweep, 1 m/s bins otherwise.
* ``best_gamma.png``: the best fixed gamma against the scenario's sidewind: the oracle's choice
  (if the oracle ran) and the best of the benchmarked fixed gammas (the one tie-break rule of
  :func:`agents.policies.search.oracle.best_index`), coloured by the backwind.
* ``metric_distributions.png``: per-policy distributions (box plots) of return, completion time,
  lock impulse, transmission impulse and peak roll, and the success rates with their Wilson
  intervals.

``python -m agents.benchmark.plots RESULTS.json DIR`` redraws them from a saved result: the file
is checked first (:mod:`agents.benchmark.results_file`), the figures' paths too (not the input,
not a link, not in a linked directory); a bad one is one line on stderr, exit status 2.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from agents.benchmark.analysis import episode_values
from agents.policies.search.oracle import best_index
from deploy_env.files import atomic_path

PLOT_FILES = ("success_vs_sidewind.png", "best_gamma.png", "metric_distributions.png")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    with atomic_path(path, "--plots", suffix=".png") as tmp:
        fig.savefig(tmp, dpi=120, bbox_inches="tight")
    return path


def _wind(results, axis: int) -> np.ndarray:
    return np.array([(s.get("wind") or [np.nan] * 3)[axis] for s in results["scenarios"]], float)


def _success_matrix(results, label) -> np.ndarray:
    """Success per scenario, averaged over the runs (training seeds)."""
    runs = results["episodes"][label]
    return np.mean([[float(r["success"]) for r in run] for run in runs], axis=0)


def plot_success_vs_sidewind(results, path):
    plt = _pyplot()
    side = _wind(results, 1)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    finite = np.isfinite(side)
    values = np.unique(side[finite])
    if values.size <= 60:
        centres, groups = values, [side == v for v in values]
    else:
        edges = np.arange(np.floor(side[finite].min()), np.ceil(side[finite].max()) + 1.0, 1.0)
        idx = np.clip(np.digitize(side, edges) - 1, 0, len(edges) - 2)
        centres = 0.5 * (edges[:-1] + edges[1:])
        groups = [(idx == b) & finite for b in range(len(centres))]
    for p in results["policies"]:
        succ = _success_matrix(results, p["label"])
        rate = [succ[g].mean() if g.any() else np.nan for g in groups]
        style = "--" if p["kind"] == "oracle" else "-"
        ax.plot(centres, rate, style, marker=".", label=p["label"])
    ax.set_xlabel("sidewind (east component of the mean wind), m/s")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.03, 1.03)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title(f"Success against sidewind: {results['scenario_set']['name']}")
    out = _save(fig, Path(path))
    plt.close(fig)
    return out


def best_listed_gamma(results) -> np.ndarray | None:
    """Per scenario, the benchmarked fixed gamma with the highest return (ties: smaller)."""
    fixed = [p for p in results["policies"] if p["kind"] in ("fixed", "best-constant")]
    if not fixed:
        return None
    gammas = np.array([p["gamma_deg"] for p in fixed])
    ret = np.array([[r["return"] for r in results["episodes"][p["label"]][0]] for p in fixed])
    return np.array([gammas[best_index(ret[:, k], gammas)] for k in range(ret.shape[1])])


def plot_best_gamma(results, path):
    plt = _pyplot()
    side, back = _wind(results, 1), _wind(results, 0)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    sc = None
    oracle = [p for p in results["policies"] if p["kind"] == "oracle"]
    if oracle:
        g = [r["gamma"] for r in results["episodes"][oracle[0]["label"]][0]]
        sc = ax.scatter(
            side, g, c=back, cmap="coolwarm", s=14, marker="o", label=oracle[0]["label"]
        )
    listed = best_listed_gamma(results)
    if listed is not None:
        sc2 = ax.scatter(
            side,
            listed,
            c=back,
            cmap="coolwarm",
            s=22,
            marker="x",
            label="best of the fixed gammas benchmarked",
        )
        sc = sc or sc2
    if sc is not None and np.nanmax(np.abs(back)) > 0:
        fig.colorbar(sc, ax=ax, label="backwind (north component), m/s")
    ax.set_xlabel("sidewind (east component of the mean wind), m/s")
    ax.set_ylabel("best fixed gamma, deg")
    ax.set_ylim(-5, 185 if listed is not None and np.max(listed) > 120 else 125)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"Best fixed gamma per scenario: {results['scenario_set']['name']}")
    out = _save(fig, Path(path))
    plt.close(fig)
    return out


PANELS = (
    ("return", "episodic return", 1.0),
    ("completion_time", "completion time (ms, successes)", 1000.0),
    ("lock_impulse", "lock impulse (N m s, successes)", 1.0),
    ("transmission_impulse", "transmission impulse (N m s)", 1.0),
    ("peak_roll_deg", "peak roll (deg)", 1.0),
)


def plot_distributions(results, path):
    plt = _pyplot()
    pols = results["policies"]
    labels = [p["label"] for p in pols]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    for ax, (metric, title, scale) in zip(axes.flat, PANELS, strict=False):
        data = []
        for p in pols:
            recs = [r for run in results["episodes"][p["label"]] for r in run]
            v = episode_values(recs, metric) * scale
            data.append(v if v.size else np.array([np.nan]))
        ax.boxplot(data, showfliers=True, flierprops={"markersize": 2})
        ax.set_xticks(range(1, len(labels) + 1), labels, rotation=60, fontsize=7, ha="right")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    ax = axes.flat[5]
    rate = np.array([p["success_rate"]["value"] for p in pols], float)
    ci = np.array([[np.nan if c is None else c for c in p["success_rate"]["ci"]] for p in pols])
    x = np.arange(len(pols))
    ax.bar(x, rate, color="tab:green", alpha=0.7)
    ax.errorbar(x, rate, yerr=[rate - ci[:, 0], ci[:, 1] - rate], fmt="none", color="k", lw=1)
    ax.set_xticks(x, labels, rotation=60, fontsize=7, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_title("success rate (Wilson 95 % CI)", fontsize=9)
    ax.grid(alpha=0.3, axis="y")
    fig.suptitle(f"Metric distributions: {results['scenario_set']['name']}")
    fig.tight_layout()
    out = _save(fig, Path(path))
    plt.close(fig)
    return out


def stage_plots(results: dict, out_dir, stage, what: str) -> list[Path]:
    """The three figures (:data:`PLOT_FILES`) drawn and staged for the directory ``out_dir``
    in ``stage`` (a :class:`~deploy_env.outputs.StagedOutputs`: moved into place with the
    command's other outputs, or not at all); their target paths."""
    d = stage.directory(out_dir, what)
    draw = (plot_success_vs_sidewind, plot_best_gamma, plot_distributions)
    for f, name in zip(draw, PLOT_FILES, strict=True):
        f(results, stage.path(d / name, what, suffix=".png"))
    return [d / name for name in PLOT_FILES]


def main(argv=None) -> int:
    from agents.benchmark.results_file import read_results
    from deploy_env.cli import Parser
    from deploy_env.files import check_outputs

    ap = Parser(prog="python -m agents.benchmark.plots", description=__doc__.split("\n")[0])
    ap.add_argument("json", type=Path, help="a benchmark run's --json")
    ap.add_argument("dir", type=Path, help="where the figures go")
    args = ap.parse_args(argv)
    try:
        check_outputs(
            [("DIR", args.dir / name) for name in PLOT_FILES],
            [("RESULTS.json", args.json)],
            dirs=[("DIR", args.dir)],
        )
        results = read_results(args.json)
    except ValueError as e:
        ap.error(str(e))
    from deploy_env.outputs import StagedOutputs

    def report(paths):
        for p in paths:
            print(f"wrote {p}", flush=True)

    with StagedOutputs(report=report) as out:  # the three figures or none
        stage_plots(results, args.dir, out, "DIR")
    return 0


if __name__ == "__main__":
    from deploy_env.cli import run

    sys.exit(run(main, prog="python -m agents.benchmark.plots"))
