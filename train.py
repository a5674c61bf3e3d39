"""Train a learned transmission policy on ``deploy_env/WingDeploy-v2`` and compare it with the
best constant gamma: ``python train.py --help`` (:mod:`agents.training`)."""

from agents.training import main

if __name__ == "__main__":
    main()
