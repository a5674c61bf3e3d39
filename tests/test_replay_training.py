"""experiments/replay_training.py: the replay of failed training deployments (issue 13's
experiment), its variables and the source it gives train.py
(agents.training.sources.FailureReplay)."""

from __future__ import annotations

import pytest

from agents.training.sources import CornerMixture, FailureReplay
from deploy_env.envs.sources import DISTRIBUTION
from experiments import replay_training as replay_mod


@pytest.mark.parametrize("text", ["-0.1", "1.5", "nan", "some"])
def test_bad_fraction_is_refused(text):
    with pytest.raises(SystemExit, match=r"REPLAY_FRACTION must be a number in \[0, 1\]"):
        replay_mod._fraction(text)


@pytest.mark.parametrize("text", ["0", "-3", "2.5", "many"])
def test_bad_buffer_is_refused(text):
    with pytest.raises(SystemExit, match="REPLAY_BUFFER must be an integer >= 1"):
        replay_mod._size(text)


def test_the_variables_make_the_replay_over_the_corner(monkeypatch):
    monkeypatch.setenv("REPLAY_FRACTION", "0.25")
    monkeypatch.setenv("REPLAY_BUFFER", "7")
    monkeypatch.delenv("CORNER_WEIGHT", raising=False)
    src = replay_mod.source_from_environment()
    assert isinstance(src, FailureReplay) and src.inner is DISTRIBUTION
    assert (src.fraction, src.size) == (0.25, 7)
    monkeypatch.setenv("CORNER_WEIGHT", "0.4")
    src = replay_mod.source_from_environment()
    assert isinstance(src.inner, CornerMixture) and src.inner.weight == 0.4
