"""Benchmark policies of ``WingDeploy-v2`` on a scenario set against the best constant gamma.

::

    python -m agents.benchmark --policies [fixed:0,30,45,60,70,90,120] [oracle] \\
        [ppo:runs/seed*] --scenarios random-v2 [--episodes N] [--validation SET] \\
        [--validation-episodes N] --json OUT.json [--csv OUT.csv] [--episodes-csv E.csv] \\
        [--markdown OUT.md] [--readme README.md] [--plots DIR] [--oracle-step 1] \\
        [--env-kwargs '{"configuration": "UD"}'] [--executor process|serial|ray] \\
        [--workers N] [--ray auto|local|ADDRESS]

Two phases.  *Validation*: every gamma of the 1-deg grid over [0, 120] (121 values) on the
validation set paired with the test set (``random-v2`` -> ``validation-random-v2``, ...;
``--validation`` overrides; it must share no seed with the test scenarios); the best mean
return (ties: the smaller gamma) is the **best constant gamma**.  *Test*: the best constant
(row ``best-constant``, the reference), then the listed policies, on the test scenarios.

Policies (:mod:`~agents.benchmark.specs`, a registry): ``fixed:G1,G2,...`` (extra rows),
``oracle[:STEP]`` (best gamma per scenario, knows the scenario), ``ALGO:RUN_DIR[,...]`` (a
glob allowed, each match one training seed; the run's config.json must name ALGO; ``learned``
takes the algorithm from it).  Scenario sets: :mod:`agents.scenarios` or a CSV/JSON file.

Statistics (:mod:`~agents.benchmark.analysis`): Wilson intervals for success rates, bootstrap
CIs over episodes, rliable's stratified bootstrap over training seeds, and against the best
constant the paired return difference (bootstrap over scenarios and seeds), P(improvement)
and the verdict: a policy *wins* only where the paired interval lies above 0.

Work (:mod:`~agents.benchmark.executors`): serial, a process pool or Ray; the results do not
depend on the executor.  Output (:mod:`~agents.benchmark.report`): the JSON has a
``"results"`` block, identical from run to run, and a ``"meta"`` block (date, host, timings).
Every input is checked before any episode runs; a bad one is one line on stderr and exit
status 2; every file is written atomically at the end (the JSON last); SIGINT or SIGTERM stop
the workers and write nothing (exit status 130 for SIGINT, 143 for SIGTERM).  The names below
load on first use (:mod:`agents.lazy`).
"""

from agents.lazy import exports

__getattr__, __dir__, __all__ = exports(
    __name__,
    {
        "EPISODE_COLUMNS": "agents.benchmark.report",
        "KINDS": "agents.benchmark.specs",
        "METRICS": "agents.benchmark.analysis",
        "README_END": "agents.benchmark.report",
        "README_PLACEHOLDER": "agents.benchmark.report",
        "README_START": "agents.benchmark.report",
        "BenchmarkError": "agents.benchmark.specs",
        "PolicyKind": "agents.benchmark.specs",
        "PolicySpec": "agents.benchmark.specs",
        "analyze": "agents.benchmark.analysis",
        "build_parser": "agents.benchmark.cli",
        "collect": "agents.benchmark.executors",
        "episode_values": "agents.benchmark.analysis",
        "episodes_csv": "agents.benchmark.report",
        "execute": "agents.benchmark.executors",
        "limit_threads": "agents.benchmark.executors",
        "main": "agents.benchmark.cli",
        "make_units": "agents.benchmark.executors",
        "markdown_table": "agents.benchmark.report",
        "parse_policies": "agents.benchmark.specs",
        "plan": "agents.benchmark.cli",
        "register": "agents.benchmark.specs",
        "results_equal": "agents.benchmark.cli",
        "run": "agents.benchmark.cli",
        "run_unit": "agents.benchmark.executors",
        "summary_csv": "agents.benchmark.report",
        "update_readme": "agents.benchmark.report",
        "write_outputs": "agents.benchmark.cli",
    },
)
