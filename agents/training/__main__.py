"""``python -m agents.training``: the same as ``python train.py`` (the sweep's runs)."""

from agents.training import main

if __name__ == "__main__":
    main()
