"""The note's findings, computed with the model: figures (PNG) and a table of key numbers.

    python -m deploy_env.figures [--out docs/figures] [--jobs 2] [--set name=value ...]

Djerassi & Viderman (1996), the note, show (Figs. 2-7) what synchronizing the two wings up to
an angle gamma (``Schedule.fixed_gamma``) does in a sidewind.  This module runs the same
experiments on the model (:mod:`deploy_env.paper.findings`, with the experiments of
:mod:`deploy_env.paper.studies`), draws them (:mod:`deploy_env.paper.plots`) and writes
(:mod:`deploy_env.paper.report`), into ``--out``:

==========================================  ===================================================
file                                        content
==========================================  ===================================================
``fig1_no_sidewind.png``                    finding 1: q9(t) = q10(t) at zero sidewind
``fig2_hinge_angles_gamma45.png``           note Fig. 2: q9, q10 against time, gamma = 45 deg
``fig3_impulse_vs_launch_speed.png``        note Fig. 3: equal lock impulses, zero sidewind
``fig4_max_sidewind_vs_gamma.png``          note Fig. 4: largest completing sidewind
``fig5_deployment_time_vs_gamma.png``       note Fig. 5: t_B, t_C at the reference sidewind
``fig6_lock_impulse_vs_gamma.png``          note Fig. 6: |I_B|, |I_C|
``fig7_peak_roll_vs_gamma.png``             note Fig. 7: largest |roll|
``fig8_head_back_wind.png``                 finding 5: LD and UD in a head or back wind
``key_numbers.json`` / ``key_numbers.md``   thresholds, peak gamma, the note's values beside
==========================================  ===================================================

Definitions (``deploy_env.paper.studies``, used by ``tests/test_findings.py`` too):

* *completes*: both wings locked (``Result.success``) within the deadline ``t_final``
  (default 1.5 s, the task's deadline), launch at 30 m/s heading north, wind constant.
* *largest completing sidewind* v*(gamma): the largest v on the grid 0, 0.25, 0.5, ... m/s
  such that **every** grid sidewind in [0, v] completes.  A grid and not a bisection: success
  is not monotonic in the sidewind (above the limit a deployment may fail, then complete again
  at a stronger wind, after the wings were blown back and re-deployed), so the first failure
  has to be found by walking up from zero.  A positive sidewind blows from the port side
  (+east, launch toward north); a negative one gives the mirror image (B and C exchanged).

``--set name=value`` overrides a field of ``AircraftParams`` (for example
``--set tail_area=0.008``), to evaluate a proposed calibration without editing params.py;
the overrides are recorded in ``key_numbers.json``.
"""

from __future__ import annotations

import ast
import dataclasses
import os
import sys
import time
from pathlib import Path

from deploy_env import cli
from deploy_env.outputs import StagedOutputs
from deploy_env.paper import plots, report
from deploy_env.paper.findings import run_study
from deploy_env.physics.params import AircraftParams

__all__ = ["parse_set", "main"]


# --------------------------------------------------------------------------------- CLI
def parse_set(items) -> dict:
    """``--set name=value`` items as AircraftParams fields (ValueError naming a bad one)."""
    fields = sorted(f.name for f in dataclasses.fields(AircraftParams))
    out = {}
    for item in items or ():
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq or not name:
            raise ValueError(f"--set expects name=value, got {item!r}")
        if name not in fields:
            raise ValueError(
                f"--set {item!r}: unknown AircraftParams field {name!r}; known: {fields}"
            )
        try:
            val = ast.literal_eval(value.strip())
        except (ValueError, SyntaxError):
            val = value
        if isinstance(val, int) and not isinstance(val, bool) and name != "n_strips":
            val = float(val)
        out[name] = val
    try:
        AircraftParams(**out)  # validates every value, naming the field and its range
    except ValueError as e:
        raise ValueError(f"--set: {e}") from None
    return out


def main(argv=None) -> int:
    ap = cli.Parser(prog="python -m deploy_env.figures", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=cli.output_dir, default="docs/figures", help="output directory")
    ap.add_argument(
        "--jobs",
        type=cli.int_in(1, 64),
        default=min(2, os.cpu_count() or 1),
        help="worker processes (1 to 64)",
    )
    ap.add_argument("--set", action="append", metavar="NAME=VALUE", help="AircraftParams override")
    ap.add_argument("--quick", action="store_true", help="coarser grids (a smoke run)")
    args = ap.parse_args(argv)
    try:
        params = AircraftParams(**parse_set(args.set))
    except ValueError as e:
        ap.error(str(e))
    out = Path(args.out)
    t_start = time.time()
    study = run_study(params, jobs=args.jobs, quick=args.quick)
    numbers = {**study["numbers"], "run_time_s": round(time.time() - t_start, 1)}
    with StagedOutputs() as stage:  # every figure and both key-number files, or none
        stage.directory(out, "--out")
        plots.draw(study["figures"], out, stage)
        report.write(numbers, out, stage)
    print(report.markdown(numbers))
    print(f"wrote {args.out} in {numbers['run_time_s']} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(cli.run(main, prog="python -m deploy_env.figures"))
