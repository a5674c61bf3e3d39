"""Search policies: they choose by running episodes with the evaluation loop.

Unlike the plain policies of :mod:`agents.policies` (``fixed_gamma``, ``learned``, ``mirror``,
``release_option``: an observation in, an action out), these know the scenario and search over
whole episodes: the oracle runs them through the evaluation loop
(:func:`agents.evaluation.evaluate`), the planner branches the same batched deployment with the
loop's scenario options and final records.

* :mod:`~agents.policies.search.oracle`: the best gamma per scenario (the open-loop ceiling)
  and the best *constant* gamma chosen on a validation set, with the one tie-break rule (the
  benchmark's ``oracle`` policy spec and its ``best-constant`` reference);
* :mod:`~agents.policies.search.planner`: the clairvoyant closed-loop planner, a rollout over
  engage / release continuations (the headroom's ``clairvoyant planner`` rows,
  ``python -m agents.benchmark.headroom``).
"""
