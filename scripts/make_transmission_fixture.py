"""Record trajectories of the rigid (infinite-capacity) transmission as a regression fixture.

Made on the model before the finite-torque transmission (commit b0f80f7); the test
``tests/test_clutch.py::test_infinite_capacity_is_the_rigid_transmission_bit_for_bit``
checks that ``transmission_torque_capacity = math.inf`` reproduces it bit for bit.  A later
change to the dynamics (aerodynamics, locks) changes these trajectories: regenerate the
fixture on the tree *before* that change is combined with a clutch change, with
``python scripts/make_transmission_fixture.py [--out PATH]`` (``--help`` writes nothing).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from deploy_env import AircraftParams, cli
from deploy_env.files import atomic_path
from deploy_env.physics.simulate import Schedule, simulate

OUT = Path(__file__).resolve().parents[1] / "tests" / "data" / "rigid_transmission_fixture.npz"

# (name, params changes, schedule, wind (N, E, D) m/s)
CASES = [
    ("gamma70_sw13", {}, Schedule.fixed_gamma(70.0), (0.0, 13.0, 0.0)),
    ("gamma120_sw22", {}, Schedule.fixed_gamma(120.0), (0.0, 22.0, 0.0)),
    ("k500_gamma45_sw13", {"wing_stiffness": 500.0}, Schedule.fixed_gamma(45.0), (0.0, 13.0, 0.0)),
    ("engage30_sw10", {}, Schedule(engage_deg=30.0), (0.0, 10.0, 0.0)),
    ("marks_sw8", {}, Schedule(engage_time=0.05, release_time=0.2), (0.0, -8.0, 0.0)),
    ("ud_gamma120_sw16", {"configuration": "UD"}, Schedule.fixed_gamma(120.0), (0.0, 16.0, 0.0)),
]


# the fuselage's flow field and Munk loads (docs/MODEL.md 2.4) came after b0f80f7: switched off,
# with the net tail of that commit, they leave its dynamics unchanged to the last bit
_LATER_TERMS_OFF = {"body_flow_field": False, "munk_k2_minus_k1": 0.0, "tail_area": 0.008}

# the RK4 sub-step of each elastic case as recorded: default_substep's omega came from LAPACK
# then, whose kernels differ between CPUs in the last bit (this value on the recording machine,
# 3 ulp below another's); pinned, so that the comparison is the same on every machine
_RECORDED_STEP = {"k500_gamma45_sw13": float.fromhex("0x1.69d30254869c3p-10")}


def _rigid_transmission() -> AircraftParams:
    names = {f.name for f in dataclasses.fields(AircraftParams)}
    changes = {}
    if "transmission_torque_capacity" in names:
        changes["transmission_torque_capacity"] = math.inf
    if "wing_seating" in names:  # the hinge-only lock and undeflected launch of b0f80f7
        changes.update(wing_seating=False, tube_preload=False)
    if "body_flow_field" in names:  # the fuselage's flow field and Munk loads, and b0f80f7's tail
        changes.update(_LATER_TERMS_OFF)
    return AircraftParams(**changes)  # with no changes: the model before the clutch


def run_cases() -> dict:
    """name -> (time, states, the first 10 metrics: those of the rigid-transmission model)."""
    out = {}
    for name, changes, sched, wind in CASES:
        p = _rigid_transmission().replace(**changes)
        r = simulate(p, sched, wind=wind, t_final=0.8, dt=_RECORDED_STEP.get(name))
        out[name] = (r.time, r.states, r.metrics[:10])
    return out


def main(argv=None) -> int:
    ap = cli.Parser(
        prog="scripts/make_transmission_fixture.py", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("--out", type=cli.output_file, default=OUT, help="the fixture (.npz)")
    args = ap.parse_args(argv)
    arrays = {}
    for name, (time, states, metrics) in run_cases().items():
        arrays[f"{name}/time"] = time
        arrays[f"{name}/states"] = states
        arrays[f"{name}/metrics"] = metrics
    with atomic_path(args.out, "--out", suffix=".npz") as tmp:
        np.savez_compressed(tmp, **arrays)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(cli.run(main))
