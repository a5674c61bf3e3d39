"""scripts/replay_training.py: the replay of failed training deployments (issue 13's experiment)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from deploy_env.envs import batch as batch_module
from deploy_env.envs.sb3 import WingDeploySB3VecEnv
from deploy_env.wind.distribution import EpisodeStreams

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"
_spec = importlib.util.spec_from_file_location(
    "replay_training_script", SCRIPTS / "replay_training.py"
)
replay_mod = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(replay_mod)


@pytest.fixture
def replay_streams(monkeypatch):
    monkeypatch.setattr(batch_module, "EpisodeStreams", replay_mod.ReplayStreams)


def winds(venv) -> np.ndarray:
    return np.array([s["wind"] for s in venv.batch.scenarios])


def test_outside_a_wrapped_batch_the_streams_are_the_plain_ones(replay_streams):
    for k in range(20):
        a = replay_mod.ReplayStreams(np.random.default_rng(k))
        b = EpisodeStreams(np.random.default_rng(k))
        assert a.entropy == b.entropy
    # an unwrapped batch under the patched class resets as before, bit for bit
    venv = WingDeploySB3VecEnv(num_envs=4)
    venv.seed(7)
    venv.reset()
    w = winds(venv)
    batch_module.EpisodeStreams = EpisodeStreams
    plain = WingDeploySB3VecEnv(num_envs=4)
    plain.seed(7)
    plain.reset()
    np.testing.assert_array_equal(w, winds(plain))


def test_a_replayed_deployment_is_the_failed_one_exactly(replay_streams):
    venv = WingDeploySB3VecEnv(num_envs=2)
    replay = replay_mod.FailureReplay(fraction=1.0, size=10)
    replay_mod.wrap_batch(venv.batch, replay)
    venv.seed(3)
    venv.reset()
    failed = venv.batch.scenarios[0]
    replay.record(0, success=False)  # slot 0's deployment failed: it enters the buffer
    assert list(replay.buffer) == [replay.entropy[0]]
    venv.batch.reset_one(1, venv.rngs[1], {})
    again = venv.batch.scenarios[1]
    assert replay.replayed[1]
    for key in failed:
        np.testing.assert_array_equal(np.asarray(again[key]), np.asarray(failed[key]), err_msg=key)
    # it completes when replayed: it leaves the buffer
    replay.record(1, success=True)
    assert not replay.buffer and replay.counts["learned"] == 1


def test_fraction_and_fifo_buffer():
    replay = replay_mod.FailureReplay(fraction=0.25, size=3)
    for slot, entropy in enumerate((11, 12, 13, 14)):
        replay.entropy[slot], replay.replayed[slot] = entropy, False
        replay.record(slot, success=False)
    assert list(replay.buffer) == [12, 13, 14]  # the oldest left first
    replay.entropy[9], replay.replayed[9] = 12, True
    replay.record(9, success=False)  # a replayed failure stays, now the newest
    assert list(replay.buffer) == [13, 14, 12]
    n = 4000
    picks = [replay.choose(EpisodeStreams(np.random.default_rng(k))) for k in range(n)]
    p = np.mean([r for _, r in picks])
    assert abs(p - 0.25) < 4 * np.sqrt(0.25 * 0.75 / n), p
    assert {e for e, r in picks if r} == {12, 13, 14}
    assert all(e not in (12, 13, 14) for e, r in picks if not r)
    # an empty buffer never replays, whatever the fraction
    empty = replay_mod.FailureReplay(fraction=1.0, size=3)
    assert not any(empty.choose(EpisodeStreams(np.random.default_rng(k)))[1] for k in range(50))
    # a slot reset before the wrap is not known and not recorded
    empty.record(5, success=False)
    assert not empty.buffer


@pytest.mark.parametrize("text", ["-0.1", "1.5", "nan", "some"])
def test_bad_fraction_is_refused(text):
    with pytest.raises(SystemExit, match=r"REPLAY_FRACTION must be a number in \[0, 1\]"):
        replay_mod._fraction(text)


@pytest.mark.parametrize("text", ["0", "-3", "2.5", "many"])
def test_bad_buffer_is_refused(text):
    with pytest.raises(SystemExit, match="REPLAY_BUFFER must be an integer >= 1"):
        replay_mod._size(text)


def test_the_corner_script_installs_for_the_replay(monkeypatch):
    monkeypatch.syspath_prepend(str(SCRIPTS))
    sys.modules.pop("corner_training", None)
    import corner_training

    assert callable(corner_training.install)
