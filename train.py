"""Train a learned transmission policy on ``deploy_env/WingDeploy-v2`` and compare it with the
best constant gamma: ``python train.py --help`` (:mod:`agents.training`)."""

import signal
import sys


def _starting(signum, frame):  # SIGINT / SIGTERM while the modules load: nothing written yet
    name = signal.Signals(signum).name
    print(f"train.py: interrupted ({name}) while starting; nothing written", file=sys.stderr)
    raise SystemExit(128 + signum)


if __name__ == "__main__":
    previous = {s: signal.signal(s, _starting) for s in (signal.SIGINT, signal.SIGTERM)}
    from agents.training import main

    for s, handler in previous.items():
        signal.signal(s, handler)
    main()
