"""``python -m agents.training``: the same as ``python train.py`` (the sweep's runs)."""

if __name__ == "__main__":
    from agents.lazy import starting

    with starting("python -m agents.training"):  # a signal while the modules load
        from agents.training import main

        main()  # its own handlers while it runs
