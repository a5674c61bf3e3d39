"""scripts/bench_env.py: ``--quick`` sets the defaults only; given values are kept."""

from __future__ import annotations

import pytest
from scripts_module import load_script


@pytest.mark.parametrize(
    "argv, seconds, warmup",
    [
        ([], 3.0, 0.5),
        (["--quick"], 0.5, 0.2),
        (["--quick", "--seconds", "2"], 2.0, 0.2),
        (["--quick", "--warmup", "0"], 0.5, 0.0),
        (["--seconds", "1.5", "--warmup", "0.1"], 1.5, 0.1),
    ],
)
def test_quick_does_not_override_given_times(argv, seconds, warmup):
    args = load_script("bench_env").parse_args(argv)
    assert (args.seconds, args.warmup) == (seconds, warmup)
