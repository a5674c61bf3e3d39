"""The environment's share of a training run: ``train.py``'s arguments, timed from inside.

Runs ``agents.training.main`` with the given arguments in this process and times every call
into the environment's core (``DeploymentBatch.step``, ``reset_one`` and ``observe``: the
compiled physics and task kernel of the training VecEnv and of the validation runs alike) by
wrapping those three methods for the duration (a measurement of this process only; nothing is
changed on disk beyond what train.py itself writes).  Prints and writes (``--profile-out``,
default ``results/profile_training.json``) the wall time, the time in the environment, its
share, and the training steps/s.

    python scripts/profile_training.py --profile-out results/profile_training.json [train.py arguments]
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str]) -> int:
    out = ROOT / "results" / "profile_training.json"
    if argv[:1] == ["--profile-out"]:
        out, argv = Path(argv[1]), argv[2:]
    from deploy_env.envs.batch import DeploymentBatch
    from deploy_env.files import atomic_write, check_output_path

    check_output_path(out, "--profile-out")
    spent = {"step": [0, 0.0], "reset_one": [0, 0.0], "observe": [0, 0.0]}
    originals = {name: getattr(DeploymentBatch, name) for name in spent}

    def timed(name):
        inner = originals[name]

        def call(self, *args, **kwargs):
            t0 = time.perf_counter()
            try:
                return inner(self, *args, **kwargs)
            finally:
                row = spent[name]
                row[0] += 1
                row[1] += time.perf_counter() - t0

        return call

    for name in spent:
        setattr(DeploymentBatch, name, timed(name))
    from agents.training import main as train_main

    t0, c0 = time.perf_counter(), time.process_time()
    try:
        train_main(argv)
    finally:
        for name, fn in originals.items():
            setattr(DeploymentBatch, name, fn)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    env = sum(t for _, t in spent.values())
    doc = {
        "argv": argv,
        "wall_s": wall,
        "cpu_s": cpu,
        "env_s": env,
        "env_share_of_wall": env / wall,
        "env_calls": {k: {"calls": c, "seconds": t} for k, (c, t) in spent.items()},
        "loadavg_end": list(os.getloadavg()),
    }
    print(
        f"wall {wall:.1f} s, CPU {cpu:.1f} s; in the environment {env:.1f} s = "
        f"{100 * env / wall:.1f} % of the wall time "
        f"({spent['step'][0]} batch steps, {spent['reset_one'][0]} resets)"
    )
    atomic_write(out, json.dumps(doc, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
