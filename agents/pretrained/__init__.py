"""Trained policies shipped with the package, loadable by name.

``load_policy("pretrained:ppo/seed0")`` (:func:`agents.policies.learned.load_policy`) and the
benchmark's ``--policies "ppo:pretrained:ppo/seed*"`` read the directory
``agents/pretrained/<name>/``: ``model.zip`` (the SB3 model), ``vecnormalize.pkl`` (its
observation normalization, where it has one), ``config.json`` (the run's configuration, as
train.py wrote it) and ``card.json``, the policy's card:

========================== ====================================================================
key                        meaning
========================== ====================================================================
``name``                   the name it is loaded by (``ppo/seed0``)
``env_id``                 the task it was trained, selected and tested on
``variant``                train.py's ``--variant`` of that task
``algo``                   the algorithm (train.py's ``--algo``)
``source``                 ``best`` (the best validation checkpoint) or ``final``; ``distilled``
``command``                the command that trained it
``code_version``           the package version and the source's revision it was trained at
``validation``             its validation score at selection (mean return, success rate)
``test``                   ``{"scenario_set", "episodes", "successes", "mean_return"}``: on the
                           first ``episodes`` scenarios of the variant's test set
                           (``tests/test_pretrained.py`` replays them: a change of the physics
                           that invalidates a policy is caught)
========================== ====================================================================

The names (a glob allowed in the benchmark): ``ppo/seed0`` .. ``ppo/seed9`` (the ten default PPO
seeds on ``WingDeploy-v2``), seed 0 of each other variant's ten (``ppo-note/seed0`` on
``WingDeployNote-v2``, ``ppo-strong/seed0`` on ``WingDeployStrong-v2``, ``ppo-gusty/seed0`` on
``WingDeployGusty-v2``), and a student per variant (``student/seed0``, ``student-note/seed0``,
``student-strong/seed0``, ``student-gusty/seed0``: distilled from the variant's ten PPO seeds).
A policy's
actions depend on torch's CPU kernels in the last bits, so a replay on another processor may
differ by a deployment in a hundred: the test allows one.
"""

from __future__ import annotations

import glob
import json
from pathlib import Path

PREFIX = "pretrained:"
ROOT = Path(__file__).resolve().parent
CARD = "card.json"


def is_pretrained(text) -> bool:
    return isinstance(text, str) and text.startswith(PREFIX)


def names() -> list[str]:
    """Every shipped policy's name, sorted."""
    return sorted(str(p.parent.relative_to(ROOT)) for p in ROOT.glob(f"*/*/{CARD}"))


def resolve(text: str) -> list[Path]:
    """The directories of ``pretrained:NAME`` (NAME may be a glob), sorted; a
    FileNotFoundError listing the shipped names when none matches."""
    name = text[len(PREFIX) :] if is_pretrained(text) else text
    if not name or ".." in Path(name).parts or Path(name).is_absolute():
        raise FileNotFoundError(f"pretrained policy {text!r}: give a name such as ppo/seed0")
    found = sorted(Path(p) for p in glob.glob(str(ROOT / name)) if (Path(p) / CARD).is_file())
    if not found:
        raise FileNotFoundError(
            f"no pretrained policy {name!r}; the shipped ones: {', '.join(names()) or 'none'}"
        )
    return found


def path(text: str) -> Path:
    """The one directory of ``pretrained:NAME`` (no glob)."""
    found = resolve(text)
    if len(found) != 1:
        raise FileNotFoundError(f"pretrained policy {text!r} names {len(found)} policies, not one")
    return found[0]


def card(text: str) -> dict:
    """The card (``card.json``) of ``pretrained:NAME``."""
    return json.loads((path(text) / CARD).read_text())
