"""Policies, their evaluation and the benchmark for ``deploy_env/WingDeploy-v2``.

``agents.policies`` (the Policy protocol: fixed gamma, oracle, learned), ``agents.evaluation``
(the loop), ``agents.stats`` (intervals), ``agents.scenarios`` (seeded sets and files),
``agents.benchmark`` (``python -m agents.benchmark``) and ``agents.training`` (``train.py``).
"""

from agents.evaluation import evaluate, summarize
from agents.policies.fixed_gamma import FixedGamma, gamma_grid
from agents.policies.oracle import best_constant, evaluate_oracle

__all__ = ["FixedGamma", "gamma_grid", "evaluate", "evaluate_oracle", "best_constant", "summarize"]
