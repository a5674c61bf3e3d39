"""Policies, their evaluation and the benchmark for ``deploy_env/WingDeploy-v2``.

``agents.policies`` (the Policy protocol: fixed gamma, learned, mirror, release option; the
search policies in ``agents.policies.search``: oracle, planner), ``agents.evaluation`` (the
loop), ``agents.stats`` (intervals), ``agents.scenarios`` (seeded sets and files),
``agents.benchmark`` (``python -m agents.benchmark``) and ``agents.training`` (``train.py``; the
release option's in ``agents.training.release_option``).  ``load_policy`` needs the agents
extra (SB3) when called, not when imported.  The names load on first use
(:mod:`agents.lazy`): ``import agents`` loads none of the modules.
"""

from agents.lazy import exports

__getattr__, __dir__, __all__ = exports(
    __name__,
    {
        "FixedGamma": "agents.policies.fixed_gamma",
        "gamma_grid": "agents.policies.fixed_gamma",
        "evaluate": "agents.evaluation",
        "evaluate_oracle": "agents.policies.search.oracle",
        "best_constant": "agents.policies.search.oracle",
        "summarize": "agents.evaluation",
        "load_policy": "agents.policies.learned",
    },
)
