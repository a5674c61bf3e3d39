"""Research experiments: runs and scans behind the README's and the docs' findings, not part of
the product (the packages ``deploy_env`` and ``agents``, the tools in ``scripts/``).  Each is a
module run from the repository's root, ``python -m experiments.NAME``; experiments/README.md
lists them.  Nothing of the library imports them."""
