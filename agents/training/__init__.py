"""Training of the learned policies: ``cli`` (train.py's flags and main), ``run`` (one run and
its final comparison), ``checkpoint`` (run files), ``callbacks`` (logger, validation, best
model, checkpoints), ``hyperparams`` (RL Zoo YAML, models).  The names load on first use
(:mod:`agents.lazy`)."""

from agents.lazy import exports

__getattr__, __dir__, __all__ = exports(
    __name__,
    {
        "build_parser": "agents.training.cli",
        "main": "agents.training.cli",
        "resolve_args": "agents.training.cli",
    },
)
