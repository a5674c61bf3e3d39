"""The policies shipped in the package (agents.pretrained): loadable by name, in the benchmark
by a glob, and each still scoring what its card says on the first scenarios of its variant's
test set (a change of the physics that invalidates a shipped policy fails here)."""

from __future__ import annotations

import pytest

from agents import pretrained
from agents.evaluation import evaluate, summarize
from agents.policies.learned import load_policy
from agents.scenarios.files import load_scenarios
from agents.scenarios.sets import FAMILIES

NAMES = pretrained.names()


def test_the_headline_policies_are_shipped():
    assert [f"ppo/seed{k}" for k in range(10)] == [n for n in NAMES if n.startswith("ppo/")]
    for variant in ("note", "strong", "gusty"):
        assert f"ppo-{variant}/seed0" in NAMES and f"student-{variant}/seed0" in NAMES
    for name in ("student/seed0",):
        assert name in NAMES
    size = sum(p.stat().st_size for p in pretrained.ROOT.rglob("*") if p.is_file())
    assert size < 5e6, f"{size / 1e6:.1f} MB shipped"


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_a_shipped_policy_scores_its_card_on_the_first_test_scenarios(name):
    card = pretrained.card(f"pretrained:{name}")
    assert card["name"] == name and card["env_id"] == FAMILIES[card["variant"]].spec.id
    test = card["test"]
    policy = load_policy(f"pretrained:{name}")
    scenarios = load_scenarios(test["scenario_set"])[: test["episodes"]]
    got = summarize(evaluate(policy, scenarios, dict(FAMILIES[card["variant"]].env_kwargs) or None))
    # torch's CPU kernels differ in the last bits across processors: one deployment of slack
    assert abs(got["successes"] - test["successes"]) <= 1, (got["successes"], test)


def test_pretrained_names_resolve_by_glob_and_refuse_unknown_ones():
    assert len(pretrained.resolve("pretrained:ppo/seed*")) == 10
    assert pretrained.path("pretrained:ppo/seed3").name == "seed3"
    with pytest.raises(FileNotFoundError, match="no pretrained policy 'ppo/seed99'; the shipped"):
        load_policy("pretrained:ppo/seed99")
    with pytest.raises(FileNotFoundError, match="names 10 policies, not one"):
        load_policy("pretrained:ppo/seed*")
    for bad in ("pretrained:", "pretrained:../x", "pretrained:/etc"):
        with pytest.raises(FileNotFoundError):
            pretrained.resolve(bad)


def test_the_benchmark_takes_pretrained_policies_by_glob():
    from agents.benchmark.specs import parse_policies

    (spec,) = parse_policies(["ppo:pretrained:ppo/seed*"])
    assert len(spec.runs) == 10 and all("agents/pretrained/ppo/seed" in r for r in spec.runs)
    from agents.benchmark.specs import BenchmarkError

    with pytest.raises(BenchmarkError, match="no pretrained policy 'nothing/x'"):
        parse_policies(["ppo:pretrained:nothing/x"])
