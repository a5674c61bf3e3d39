"""Train a learned transmission policy on ``deploy_env/WingDeploy-v2`` and compare it with the
best constant gamma: ``python train.py --help`` (:mod:`agents.training`)."""

if __name__ == "__main__":
    from agents.lazy import starting

    with starting("train.py"):  # a signal while the modules load: nothing written yet
        from agents.training import main

        main()  # its own handlers while it runs
