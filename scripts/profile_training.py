"""The environment's share of a training run: ``train.py``'s arguments, timed from inside.

Runs ``agents.training.main`` with the given arguments in this process and times every call
into the environment's core (``DeploymentBatch.step``, ``reset_one`` and ``observe``: the
compiled physics and task kernel of the training VecEnv and of the validation runs alike) by
wrapping those three methods for the duration (a measurement of this process only; nothing is
changed on disk beyond what train.py itself writes).  It also times the whole environment as
the learner sees it: the training VecEnv's ``step_wait`` and ``reset`` (its Python around the
core included: each sub-env's info dict, the reset infos) and the core's calls from elsewhere
(the validations).  Prints and writes (``--profile-out``, default
``results/profile_training.json``) the wall time, the time in the environment (core and
whole), its share (of the training phase, the validations included, and of the whole run),
and the training steps/s.  The kernels are compiled (or loaded from numba's cache) before the timing
starts, so that a checkout with a cold cache does not count its compilation as the
environment's time.  Before anything runs, train.py's arguments are checked as train.py checks
them, and ``--profile-out`` must be a writable file path outside the run directory (``--out``),
every file of which is train.py's; a refusal is one line on stderr (exit status 2).

    python scripts/profile_training.py --profile-out results/profile_training.json [train.py arguments]
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROG = "scripts/profile_training.py"


def warm_up() -> float:
    """Compile the environment's kernels (or load them from numba's cache) before anything is
    timed; returns the seconds it took.  In a checkout whose cache is cold the first reset and
    step compile them (tens of seconds), which is not the environment's running time; every
    variant and observation set runs the same compiled kernels."""
    import gymnasium as gym
    import numpy as np

    import deploy_env  # noqa: F401  (registers the environments)

    t0 = time.perf_counter()
    venv = gym.make_vec(
        "deploy_env/WingDeploy-v2", num_envs=2, vectorization_mode="vector_entry_point"
    )
    venv.reset(seed=0)
    for _ in range(3):
        venv.step(np.ones(2, dtype=np.int64))
    venv.close()
    return time.perf_counter() - t0


def fail(message: str) -> SystemExit:
    """Print ``scripts/profile_training.py: error: message`` on stderr; the SystemExit(2) to
    raise.  Written here, not imported: the script also profiles older checkouts (first on
    ``PYTHONPATH``), so it uses only what they have too."""
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return SystemExit(2)


def main(argv: list[str]) -> int:
    from deploy_env.envs.batch import DeploymentBatch
    from deploy_env.files import OutputPathError, atomic_write, check_output_path

    out = ROOT / "results" / "profile_training.json"
    if argv[:1] == ["--profile-out"]:
        if len(argv) < 2:
            raise fail("--profile-out needs a file path")
        out, argv = Path(argv[1]), argv[2:]
    import agents.training.cli as training_cli

    run_dir = training_cli.resolve_args(argv)[0].out  # train.py's refusals, as train.py's
    try:
        check_output_path(out, "--profile-out")
    except OutputPathError as e:
        raise fail(str(e)) from None
    run_real, out_real = Path(os.path.realpath(run_dir)), Path(os.path.realpath(out))
    if out_real == run_real or run_real in out_real.parents:
        raise fail(
            f"--profile-out {out}: lies inside the run directory --out {run_dir}, whose files "
            "are train.py's; give a path outside it",
        )
    from deploy_env.envs.sb3 import WingDeploySB3VecEnv

    warm_s = warm_up()
    # the core: the batch's calls, wherever they come from; the whole: the training VecEnv's
    # own calls (its Python around the batch included: the per-sub-env infos, the resets'
    # infos) and the core's calls from elsewhere (the validations)
    spent = {"step": [0, 0.0], "reset_one": [0, 0.0], "observe": [0, 0.0]}
    vec_spent = {"step_wait": [0, 0.0], "reset": [0, 0.0]}
    outside = [0.0]  # the core's seconds outside the VecEnv's calls
    depth = [0]  # VecEnv calls under way
    targets = [(DeploymentBatch, name, spent) for name in spent]
    targets += [(WingDeploySB3VecEnv, name, vec_spent) for name in vec_spent]
    originals = [(cls, name, getattr(cls, name)) for cls, name, _ in targets]

    def timed(inner, name, table):
        nest = 0 if table is spent else 1  # a VecEnv call encloses the core's calls it makes

        def call(self, *args, **kwargs):
            depth[0] += nest
            t0 = time.perf_counter()
            try:
                return inner(self, *args, **kwargs)
            finally:
                dt = time.perf_counter() - t0
                depth[0] -= nest
                row = table[name]
                row[0] += 1
                row[1] += dt
                if depth[0] == 0 and not nest:  # a core call that no VecEnv call encloses
                    outside[0] += dt

        return call

    for (cls, name, table), (_, _, inner) in zip(targets, originals, strict=True):
        setattr(cls, name, timed(inner, name, table))

    def totals() -> tuple[float, float]:
        """(the core's seconds, the whole environment's seconds) so far."""
        core = sum(t for _, t in spent.values())
        return core, sum(t for _, t in vec_spent.values()) + outside[0]

    comparison = training_cli.final_comparison
    at_comparison = []  # the environment's times when the final comparison starts

    def timed_comparison(*args, **kwargs):
        at_comparison.append(totals())
        return comparison(*args, **kwargs)

    training_cli.final_comparison = timed_comparison
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        result = training_cli.main(argv)
    finally:
        for cls, name, fn in originals:
            setattr(cls, name, fn)
        training_cli.final_comparison = comparison
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    env, whole = totals()
    train_s = float(result["train_seconds"])
    env_train, whole_train = at_comparison[0] if at_comparison else (env, whole)
    doc = {
        "argv": argv,
        "wall_s": wall,
        "cpu_s": cpu,
        "env_s": env,
        "env_share_of_wall": env / wall,
        "train_s": train_s,
        "timesteps": int(result["num_timesteps"]),
        "train_steps_per_s": int(result["num_timesteps"]) / train_s,
        "env_in_training_s": env_train,
        "env_share_of_training": env_train / train_s,
        "env_calls": {k: {"calls": c, "seconds": t} for k, (c, t) in spent.items()},
        "whole_env_in_training_s": whole_train,
        "whole_env_share_of_training": whole_train / train_s,
        "vecenv_calls": {k: {"calls": c, "seconds": t} for k, (c, t) in vec_spent.items()},
        "warm_up_s": warm_s,
        "loadavg_end": list(os.getloadavg()),
    }
    print(
        f"training {train_s:.1f} s ({doc['train_steps_per_s']:,.0f} steps/s), of it in the "
        f"environment {env_train:.1f} s = {100 * env_train / train_s:.1f} % (with the "
        f"training VecEnv's Python {whole_train:.1f} s = {100 * whole_train / train_s:.1f} %); "
        "whole run wall "
        f"{wall:.1f} s, CPU {cpu:.1f} s, in the environment {env:.1f} s"
    )
    atomic_write(out, json.dumps(doc, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
