"""Finding 5 over the launch the note does not give: the first-attempt thresholds of LD and UD.

The note says a backwind above 11 m/s stops LD and a front wind of 5 m/s stops UD; it gives
neither the launch speed nor the tube's elevation (docs/findings.md, finding 5).  This scan
launches both configurations at every (speed, elevation) of the grids, without sidewind, and
walks head and back winds up a 0.5 m/s grid to the first that stops the deployment within
0.5 s (``paper.studies.SHORT_DEADLINE``, first attempt).  Per setting it prints the four
thresholds (m/s; "-" = none up to the top) and a summary: how many settings have the note's
pairing (a backwind stops LD, a front wind stops UD, neither the other way) and, among them,
the largest ratio LD backwind / UD front wind (the note's: 11 / 5 = 2.2, issue 12 asks >= 2).

    python -m experiments.finding5_launch_scan                       # 110 settings, ~15 s
    python -m experiments.finding5_launch_scan --set wing_incidence_deg=4 --speeds 10 12 15
"""

from __future__ import annotations

import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from deploy_env import cli
from deploy_env.paper.figures import parse_set
from deploy_env.paper.studies import SHORT_DEADLINE, completion
from deploy_env.physics.params import AircraftParams

SPEEDS = (8, 9, 10, 11, 12, 13, 14, 15, 16, 18, 20)  # m/s
ELEVATIONS = (0, 10, 20, 30, 40, 45, 50, 60, 70, 80)  # deg
STEP, TOP = 0.5, 30.0  # m/s, the wind grid


def first_stopping_wind(configuration, sign, speed, elevation, overrides) -> float | None:
    """The weakest wind of the grid (north component sign x w; + = backwind) that stops the
    deployment within the first attempt, or None."""
    p = AircraftParams(configuration=configuration, launch_elevation_deg=elevation, **overrides)
    for w in np.arange(STEP, TOP + 1e-9, STEP):
        c = completion(
            p, 0.0, (sign * float(w), 0.0, 0.0), launch_speed=speed, t_final=SHORT_DEADLINE
        )
        if not c["success"]:
            return float(w)
    return None


def _setting(job) -> dict:
    speed, elevation, overrides = job
    out = {"speed": speed, "elevation": elevation}
    for cfg in ("LD", "UD"):
        out[f"{cfg}_back"] = first_stopping_wind(cfg, 1.0, speed, elevation, overrides)
        out[f"{cfg}_front"] = first_stopping_wind(cfg, -1.0, speed, elevation, overrides)
    return out


def summarise(rows: list[dict]) -> dict:
    """Settings with the note's pairing, and the best LD/UD ratio among them."""
    paired = [
        r
        for r in rows
        if r["LD_back"] and r["UD_front"] and r["LD_front"] is None and r["UD_back"] is None
    ]
    best = max(paired, key=lambda r: r["LD_back"] / r["UD_front"], default=None)
    return {
        "settings": len(rows),
        "with_the_notes_pairing": len(paired),
        "best_ratio": None if best is None else best["LD_back"] / best["UD_front"],
        "best_setting": best,
    }


def main(argv=None) -> int:
    ap = cli.Parser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", type=cli.float_in(1, 60, "m/s"), nargs="+", default=SPEEDS)
    ap.add_argument(
        "--elevations", type=cli.float_in(-90, 90, "deg"), nargs="+", default=ELEVATIONS
    )
    ap.add_argument("--set", nargs="*", default=[], metavar="FIELD=VALUE", help="AircraftParams")
    ap.add_argument("--jobs", type=cli.int_in(1, 64), default=2)
    ap.add_argument("--json", type=cli.output_file, default=None)
    args = ap.parse_args(argv)
    overrides = parse_set(args.set)
    jobs = [(float(s), float(e), overrides) for s in args.speeds for e in args.elevations]
    if args.jobs == 1:
        rows = [_setting(j) for j in jobs]
    else:
        with ProcessPoolExecutor(args.jobs) as pool:
            rows = list(pool.map(_setting, jobs))
    fmt = lambda x: "   -" if x is None else f"{x:4.1f}"  # noqa: E731
    print("speed  elev   LD back  LD front  UD back  UD front   (m/s, first attempt)")
    for r in rows:
        print(
            f"{r['speed']:5.1f} {r['elevation']:5.1f}   {fmt(r['LD_back'])}     {fmt(r['LD_front'])}"
            f"     {fmt(r['UD_back'])}     {fmt(r['UD_front'])}"
        )
    s = summarise(rows)
    print(json.dumps(s))
    if args.json is not None:
        args.json.write_text(json.dumps({"overrides": overrides, "rows": rows, "summary": s}))
    return 0


if __name__ == "__main__":
    raise SystemExit(cli.run(main))
