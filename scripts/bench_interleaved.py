"""This checkout and another side by side in one process, their cases interleaved.

``bench_env.py --against`` and ``bench_physics.py --against`` run one process per checkout and
round.  On a shared host a process keeps the speed it started with for its whole life (the
CartPole-v1 yardstick, the same code in both, moves by 15-30 % between processes), so those
runs do not resolve a change of a few percent.  Here both versions live in one process: REF's
``deploy_env/`` is copied into a temporary directory as the package ``deploy_env_ref`` (its own
imports renamed; removed at the end), and each pair times one chunk of every case in this
version and in REF, in alternating order.  A pair's speed-up is REF's CPU time over this
version's; the table gives the median and the range over the pairs.  CartPole-v1 timed twice
the same way (the same class both times) is the method's own noise: its speed-up is 1 but for
that noise.

Cases (CPU time, ``time.process_time``): the single env unwrapped with random actions, resets
included; its ``reset()`` alone (the next episode of its generator: the default wind drawn and
packed, the start written); the vector env at N = 256, serial kernel, random actions; ``simulate`` from launch
to both wings locked at gamma 70 in a 13 m/s sidewind, rigid and k = 500.  Each version's env
classes come from its own registration of its default task (``deploy_env.ENV_ID``), so REF may
be any version with that public API; each version's registration is read before the next is
imported (REF's registers the same ids over this version's), and a registration that is not
the version's own is refused.

    python scripts/bench_interleaved.py --against REF [--pairs 20] [--out FILE]
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import os
import re
import shutil
import statistics
import sys
import tempfile
import warnings
from pathlib import Path

from deploy_env import cli
from deploy_env.files import atomic_write

ROOT = Path(__file__).resolve().parents[1]

REF_PACKAGE = "deploy_env_ref"
_IMPORT_NAME = re.compile(r"\bdeploy_env\b(?=[.\s]|$)", re.MULTILINE)


def renamed_copy(tree: Path, dest: Path, name: str = REF_PACKAGE) -> Path:
    """Copy ``tree/deploy_env`` to ``dest/name`` with every ``deploy_env`` module name in its
    Python files (imports, entry points) renamed to ``name``; ids such as
    ``deploy_env/WingDeploy-v2`` are kept.  Returns the package's directory."""
    target = dest / name
    shutil.copytree(
        tree / "deploy_env", target, ignore=shutil.ignore_patterns("__pycache__", "*.pyc")
    )
    for path in target.rglob("*.py"):
        text = path.read_text()
        path.write_text(_IMPORT_NAME.sub(name, text))
    return target


def import_copy(package_dir: Path):
    """Import the renamed copy at ``package_dir`` as the package of its directory's name
    (without touching ``sys.path``: its submodules are found through the package's path)."""
    name = package_dir.name
    spec = importlib.util.spec_from_file_location(
        name, package_dir / "__init__.py", submodule_search_locations=[str(package_dir)]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _version(package: str) -> dict:
    """The cases of one imported package (this checkout's or REF's), as closures that time one
    chunk and return CPU seconds per unit."""
    import bench_env
    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    module = importlib.import_module(package)
    spec = gym.spec(module.ENV_ID)  # read at once: REF may register the same id
    for entry in (spec.entry_point, spec.vector_entry_point):
        if not entry.startswith(f"{package}."):
            raise RuntimeError(
                f"{module.ENV_ID} is registered to {entry}, not to {package}: another "
                "version registered the same id after it (read each version's spec before "
                "the next version is imported)"
            )
    single = load_env_creator(spec.entry_point)(**spec.kwargs)
    vector = load_env_creator(spec.vector_entry_point)(num_envs=256, **spec.kwargs)
    vector.reset(seed=0)
    resetting = load_env_creator(spec.entry_point)(**spec.kwargs)
    resetting.reset(seed=0)

    def deployment(stiffness, reps):
        params = module.AircraftParams(wing_stiffness=stiffness)
        schedule = module.Schedule.fixed_gamma(70.0)
        wind = (0.0, 13.0, 0.0)
        return bench_env.cpu_per_call(
            lambda: module.simulate(params, schedule, wind=wind, record_interval=5e-3), reps
        )

    cases = {
        "single_env_random_us": (
            bench_env.cpu_per_call(bench_env.single_env_stepper(single, "random"), 3000),
            1e6,
        ),
        "single_env_reset_us": (bench_env.cpu_per_call(resetting.reset, 1000), 1e6),
        "vector_256_serial_us_per_env_step": (
            bench_env.cpu_per_call(bench_env.batch_stepper(vector, 256), 20, 256),
            1e6,
        ),
        "rigid_gamma70_sw13_ms": (deployment(float("inf"), 10), 1e3),
        "k500_gamma70_sw13_ms": (deployment(500.0, 4), 1e3),
    }
    for run, _ in cases.values():  # compile or load the kernels, fill the caches
        run()
    return {"env_id": module.ENV_ID, "cases": cases}


def interleave(now: dict, ref: dict, pairs: int) -> dict:
    """Per case: every pair's (this version, REF) figures and REF / this version."""
    import bench_env
    from gymnasium.envs.classic_control.cartpole import CartPoleEnv

    cart = bench_env.cpu_per_call(bench_env.single_env_stepper(CartPoleEnv(), "random"), 20000)
    cart()
    cases = {k: (v, ref["cases"][k]) for k, v in now["cases"].items()}
    cases["cartpole_us_control"] = ((cart, 1e6), (cart, 1e6))
    out = {key: {"now": [], "ref": [], "speedup": []} for key in cases}
    for p in range(pairs):
        for key, ((run_now, scale), (run_ref, _)) in cases.items():
            if p % 2 == 0:
                a = run_now()
                b = run_ref()
            else:
                b = run_ref()
                a = run_now()
            out[key]["now"].append(scale * a)
            out[key]["ref"].append(scale * b)
            out[key]["speedup"].append(b / a)
    return out


def summary(samples: dict) -> dict:
    return {
        key: {
            "now_median": statistics.median(s["now"]),
            "ref_median": statistics.median(s["ref"]),
            "speedup_median": statistics.median(s["speedup"]),
            "speedup_range": [min(s["speedup"]), max(s["speedup"])],
        }
        for key, s in samples.items()
    }


def main(args) -> int:
    import side_by_side as sbs

    warnings.filterwarnings("ignore", message=".*Overriding environment.*")
    load_start = sbs.loadavg()
    with sbs.checkout(args.against) as tree, tempfile.TemporaryDirectory() as tmp:
        print(f"compiling or loading both versions (REF from {tree}) ...", flush=True)
        now = _version("deploy_env")  # before REF's import registers its own env ids
        import_copy(renamed_copy(Path(tree), Path(tmp)))
        ref = _version(REF_PACKAGE)
        print(f"{args.pairs} interleaved pairs ...", flush=True)
        samples = interleave(now, ref, args.pairs)
    result = {
        "against": args.against,
        "env_ids": {"now": now["env_id"], "ref": ref["env_id"]},
        "pairs": args.pairs,
        "loadavg_start": load_start,
        "loadavg_end": sbs.loadavg(),
        "cpu_count": os.cpu_count(),
        "summary": summary(samples),
        "samples": samples,
    }
    print(f"{'case':36s} {'now':>9s} {'ref':>9s}  speed-up (median of pairs; range)")
    for key, row in result["summary"].items():
        lo, hi = row["speedup_range"]
        print(
            f"{key:36s} {row['now_median']:9.3f} {row['ref_median']:9.3f}  "
            f"{row['speedup_median']:.3f} [{lo:.3f}, {hi:.3f}]"
        )
    print(f"load average at start / end: {result['loadavg_start']} / {result['loadavg_end']}")
    atomic_write(args.out, json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


def _parse(argv=None):
    ap = cli.Parser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--against",
        required=True,
        metavar="REF",
        help="another checkout: a directory holding deploy_env/ or a git revision",
    )
    ap.add_argument("--pairs", type=cli.int_in(2, 1000), default=20, help="interleaved pairs")
    ap.add_argument(
        "--out",
        type=lambda text: cli.output_file(text if Path(text).is_absolute() else ROOT / text),
        default="results/bench_interleaved.json",
        help="JSON output path (relative: to the repository)",
    )
    return ap.parse_args(argv)


if __name__ == "__main__":
    raise SystemExit(cli.run(lambda argv: main(_parse(argv))))
