"""Search episodes for a hinge angle outside [0, gamma0] after a step (the property test's check).

Random actions (engage with probability ``--p-engage``, the property test's rule: the action
generator is ``default_rng(seed)``) in one pinned scenario, over a range of seeds; prints every
episode in which q9 or q10 ends a step below -1e-12 rad or above gamma0 + 1e-12 rad.  The
fold-back-stop bug of docs/MODEL.md ("Crossings that turn back inside a step") was found with

    python -m experiments.hinge_bounds_search --configuration UD --wind 45 0 0 --w20 0.0156 \\
        --altitude 5 --seeds 0 600

(before the fix 12 of 600 seeds, e.g. seed 122: q9 = -3.99e-6 rad at step 81; after it none).
"""

from __future__ import annotations

import math

import numpy as np

from deploy_env import cli
from deploy_env.envs.wing_deploy import WingDeployEnv

TOL = 1e-12  # rad, as tests/test_properties.py


def first_violation(env: WingDeployEnv, options: dict, seed: int, p_engage: float):
    """(step, q9, q10) of the first step that leaves a hinge angle outside [0, gamma0], or None."""
    gamma0 = env.config.params.gamma0
    env.reset(seed=seed, options=options)
    rng = np.random.default_rng(seed)
    for n in range(env.max_episode_steps):
        _, _, terminated, truncated, _ = env.step(int(rng.random() < p_engage))
        q = env.state[9:11]
        if q.min() < -TOL or q.max() > gamma0 + TOL:
            return n, float(q[0]), float(q[1])
        if terminated or truncated:
            return None
    return None


def main(argv=None) -> int:
    ap = cli.Parser(description=__doc__.splitlines()[0])
    ap.add_argument("--configuration", choices=["LD", "UD"], default="UD")
    ap.add_argument("--stiffness", default="rigid", help='"rigid" or N m/rad')
    ap.add_argument("--wind", type=cli.float_in(-60, 60, "m/s"), nargs=3, default=[45.0, 0, 0])
    ap.add_argument("--launch-speed", type=cli.float_in(0, 100, "m/s"), default=0.0)
    ap.add_argument("--air-density", type=cli.float_in(0.3, 1.5, "kg/m^3"), default=1.328)
    ap.add_argument("--spring-preload", type=cli.float_in(0, 5, "N m"), default=0.0)
    ap.add_argument("--w20", type=cli.float_in(0, 60, "m/s"), default=None, help="turbulence")
    ap.add_argument("--altitude", type=cli.float_in(3.048, 304.8, "m"), default=5.0)
    ap.add_argument("--p-engage", type=cli.float_in(0, 1), nargs="+", default=[0.5])
    ap.add_argument("--seeds", type=cli.int_in(0), nargs=2, default=[0, 100], help="[lo, hi)")
    args = ap.parse_args(argv)
    stiffness = args.stiffness if args.stiffness == "rigid" else float(args.stiffness)
    env = WingDeployEnv(configuration=args.configuration, stiffness=stiffness, deadline=1.5)
    options = {
        "wind": tuple(args.wind),
        "launch_speed": args.launch_speed,
        "air_density": args.air_density,
        "spring_preload": args.spring_preload,
    }
    if args.w20 is not None:
        options["turbulence"] = {"w20": args.w20, "altitude": args.altitude}
    hits = runs = 0
    for seed in range(*args.seeds):
        for p in args.p_engage:
            runs += 1
            found = first_violation(env, options, seed, p)
            if found is not None:
                hits += 1
                n, q9, q10 = found
                print(f"seed {seed} p_engage {p:g}: step {n}, q9 = {q9:.3e}, q10 = {q10:.3e} rad")
    frac = hits / runs if runs else math.nan
    print(f"{hits} of {runs} episodes left [0, gamma0] ({frac:.3f})")
    return 1 if hits else 0


if __name__ == "__main__":
    raise SystemExit(cli.run(main))
