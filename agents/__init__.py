"""Policies, their evaluation and the benchmark for ``deploy_env/WingDeploy-v2``.

``agents.policies`` (the Policy protocol: fixed gamma, learned, mirror, release option; the
search policies in ``agents.policies.search``: oracle, planner), ``agents.evaluation`` (the
loop), ``agents.stats`` (intervals), ``agents.scenarios`` (seeded sets and files),
``agents.benchmark`` (``python -m agents.benchmark``) and ``agents.training`` (``train.py``; the
release option's in ``agents.training.release_option``).  ``load_policy`` needs the agents
extra (SB3) when called, not when imported.
"""

from agents.evaluation import evaluate, summarize
from agents.policies.fixed_gamma import FixedGamma, gamma_grid
from agents.policies.learned import load_policy
from agents.policies.search.oracle import best_constant, evaluate_oracle

__all__ = [
    "FixedGamma",
    "gamma_grid",
    "evaluate",
    "evaluate_oracle",
    "best_constant",
    "summarize",
    "load_policy",
]
