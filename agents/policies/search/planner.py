"""A clairvoyant closed-loop planner: a lower bound on the ceiling of any transmission policy.

It knows the scenario (the whole wind, gusts and turbulence included) and searches sequences
of engage / release actions, re-engagement included, by *rollout* (Bertsekas, "Rollout
algorithms", 1997; Bertsekas, "Reinforcement Learning and Optimal Control", 2019, ch. 2): at
every ``every``-th control instant it branches the deployment (an exact copy,
:meth:`~deploy_env.envs.batch.DeploymentBatch.copy_slot`), tries both actions now, each
followed by every base continuation, runs each branch to the end, and takes the action of the
best branch.  The base continuations are the note's rule from the current state on, for each
gamma of ``gammas``: engaged while the mean hinge angle is below gamma, then released for good
(the latch of :class:`~agents.policies.fixed_gamma.FixedGamma`); gamma = 0 is "released from
now on", gamma = ``NEVER`` "engaged from now on".  A branch that starts released and then
follows a gamma above the current angle re-engages the transmission.  ``base_policies`` adds
memoryless closed-loop continuations (anything with SB3's ``predict``, e.g. trained PPO
models): rollout improves on every base it is given (Bertsekas' cost improvement).

Guarantees (tested): every branch is simulated exactly, so the planner's return is at least
that of the best first-instant branch, which includes FixedGamma(gamma) for every gamma of the
grid and of ``extra_gammas`` (pass the open-loop oracle's gamma to have the planner at least
as good as the oracle) and every base policy run from the launch; and the return never falls
from one decision to the next, since the branch followed so far (with its latch) is always
among the candidates.

It is a *lower bound* on the ceiling of any policy, not the ceiling: the search is a rollout
over these continuations, not an exhaustive one.  On the first 1000 scenarios of random-v2
the gamma rules alone saved 4 of the open-loop oracle's 28 failures, whereas ten PPO seeds
between them complete 987 of the 1000; with those ten models as base policies it saves 15
(987 in all; README, "10 training seeds").

Cost: per decision 2 x (len(gammas) + extras + len(base_policies)) + 1 branches run to the
end, side by side in one batch; with the default 13 gammas and a decision every 2 steps, about
1-3 s a scenario.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agents.evaluation import FINAL_KEYS, scenario_options
from agents.policies.fixed_gamma import check_gamma, gamma_reached, mean_hinge_deg
from deploy_env import checks
from deploy_env.envs.batch import DeploymentBatch, make_config, validate_options
from deploy_env.envs.config import safety_steps
from deploy_env.envs.episodes import step_episodes
from deploy_env.seed_sequence import seed_generator

NEVER = 1e9  # a gamma never reached: "engaged from now on"
DEFAULT_GAMMAS = tuple(float(g) for g in np.arange(0.0, 121.0, 10.0)) + (NEVER,)


class ClairvoyantPlanner:
    """Rollout planner over engage / release sequences (see the module docstring).

    ``gammas``: the base continuations' release angles (deg; ``NEVER`` allowed);
    ``base_policies``: memoryless policies (SB3's ``predict``, called with ``state=None``) as
    further continuations; ``every``: decide every ``every`` control steps (between decisions
    it follows the chosen branch's rule); ``horizon_s``: no new decisions after this time (s;
    the chosen rule is then followed to the end).
    """

    def __init__(
        self,
        env_kwargs: dict | None = None,
        *,
        gammas: Sequence[float] = DEFAULT_GAMMAS,
        base_policies: Sequence = (),
        every: int = 2,
        horizon_s: float | None = None,
    ):
        self.cfg = make_config(**(env_kwargs or {}))
        self.base_policies = tuple(base_policies)
        for j, pol in enumerate(self.base_policies):
            if not callable(getattr(pol, "predict", None)):
                raise ValueError(f"base_policies[{j}] has no predict method: {pol!r}")
            if getattr(pol, "recurrent", False):
                raise ValueError(
                    f"base_policies[{j}] is recurrent; the planner's branches carry no policy "
                    "state, so only memoryless policies are allowed"
                )
        g = [NEVER if float(x) >= NEVER else check_gamma(x) for x in gammas]
        if not g:
            raise ValueError("gammas must hold at least one release angle")
        self.gammas = tuple(g)
        self.every = checks.integer("every (control steps)", every, 1, 1000)
        self.horizon_s = (
            self.cfg.deadline
            if horizon_s is None
            else checks.number("horizon_s", horizon_s, 0.0, self.cfg.deadline, unit="s")
        )

    def plan(self, scenario: dict, extra_gammas: Sequence[float] = ()) -> dict:
        """One planned episode of ``scenario``: its record (keys as
        :func:`~agents.evaluation.evaluate`'s) plus ``actions`` (the action of every step),
        ``switches`` (number of action changes) and ``reengaged`` (an engagement after a
        release)."""
        cfg = self.cfg
        if "seed" not in scenario:
            raise ValueError("the scenario has no 'seed'")
        opts = validate_options(scenario_options(scenario), cfg)
        gam = np.array(self.gammas + tuple(check_gamma(x) for x in extra_gammas))
        nbase = gam.size + len(self.base_policies)
        nb = 2 * nbase + 1  # branches: (action now, continuation) pairs and the incumbent
        batch = DeploymentBatch(cfg, 1 + nb)
        batch.reset_one(0, seed_generator(int(scenario["seed"])), opts)
        max_steps = safety_steps(cfg)
        first = np.repeat(np.array([0, 1], np.int64), nbase)
        # continuation of each (action now, continuation) branch: a gamma rule (policy -1) or
        # base policy j (its gamma NEVER, unused)
        pol = np.concatenate([np.full(gam.size, -1), np.arange(len(self.base_policies))])
        gpad = np.concatenate([gam, np.full(len(self.base_policies), NEVER)])
        branches = (first, np.concatenate([gpad, gpad]), np.concatenate([pol, pol]))
        # the incumbent continuation: (gamma, latched, policy); initially the best branch at t = 0
        inc = (NEVER, False, -1)
        obs = batch.observe()
        total, actions = 0.0, []
        step = 0
        done = False
        while not done:
            decide = step % self.every == 0 and batch.T[0] < self.horizon_s - 1e-12
            if decide:
                a, inc = self._choose(batch, obs, branches, inc, max_steps)
            else:  # follow the chosen branch's continuation
                a, inc = self._follow(obs[:1], inc)
            act = np.zeros(1 + nb, np.int64)
            act[0] = a
            live = np.zeros(1 + nb, bool)
            live[0] = True
            now = step_episodes(batch, act, live, max_steps)
            obs = now.obs
            total += float(now.reward[0])
            actions.append(a)
            step += 1
            done = 0 in now.final
        end = now.final[0]
        rec = {k: end[k] for k in FINAL_KEYS}
        acts = np.array(actions)
        switches = int(np.count_nonzero(np.diff(acts)))
        on = np.flatnonzero(acts == 1)
        off = np.flatnonzero(acts == 0)
        reengaged = bool(off.size and on.size and on.max() > off.min())
        return rec | {
            "return": total,
            "length": step,
            "release_deg": end["release_deg"],
            "truncated": bool(now.truncated[0]),
            "actions": acts.tolist(),
            "switches": switches,
            "reengaged": reengaged,
        }

    # ------------------------------------------------------------------ one decision
    def _follow(self, obs, inc):
        """The incumbent continuation's action on deployment 0's observation, and the
        incumbent with its latch updated."""
        gamma, latched, j = inc
        if j >= 0:
            return int(np.asarray(self.base_policies[j].predict(obs)[0]).reshape(-1)[0]), inc
        latched = latched or bool(gamma_reached(mean_hinge_deg(obs)[0], gamma))
        return (0 if latched else 1), (gamma, latched, j)

    def _continue(self, o, g, latched, pol):
        """The branches' actions from their continuations: the latch rule of their gamma, or
        their base policy (on its rows of ``o``)."""
        act = np.where(latched, 0, 1).astype(np.int64)
        for j, policy in enumerate(self.base_policies):
            rows = np.flatnonzero(pol == j)
            if rows.size:
                act[rows] = np.asarray(policy.predict(o[rows])[0]).reshape(-1)
        return act

    def _choose(self, batch, obs, branches, inc, max_steps):
        """Run every branch from deployment 0's state to the end; return the best branch's
        action now and its continuation from the next step on (gamma, latched, policy).
        Branch order (the tie-break: the first best): the incumbent, then (released now,
        continuation) and (engaged now, continuation)."""
        first, branch_gamma, branch_pol = branches
        nb = batch.n - 1
        slots = np.arange(1, 1 + nb)
        batch.copy_slot(0, slots)
        mean0 = mean_hinge_deg(obs[:1])[0]
        # branch 0 (slot 1): the incumbent with its latch; then the (first, continuation) pairs
        g = np.concatenate([[inc[0]], branch_gamma])
        pol = np.concatenate([[inc[2]], branch_pol])
        a_inc, inc_now = self._follow(obs[:1], inc)
        latched = np.zeros(nb, bool)
        latched[0] = inc_now[1]
        a0 = np.concatenate([[a_inc], first])
        # a branch that starts released latches a gamma already passed (it never re-engages
        # toward an angle below it) and follows its gamma otherwise
        latched[1:] = gamma_reached(mean0, g[1:])
        latched_now = latched.copy()
        ret = np.zeros(1 + nb)
        live = np.zeros(1 + nb, bool)
        live[1:] = True
        act = np.zeros(1 + nb, np.int64)
        act[1:] = a0
        o = obs.copy()
        firstly = True
        while live.any():
            if not firstly:
                latched |= gamma_reached(mean_hinge_deg(o[1:]), g)
                act[1:] = self._continue(o[1:], g, latched, pol)
            firstly = False
            branch = step_episodes(batch, act, live, max_steps, end_info=False)
            o = branch.obs
            ret[live] += branch.reward[live]
            live[branch.ended] = False
        best = int(np.argmax(ret[1:]))  # the first maximum: the incumbent wins ties
        # the continuation from the next step on: the branch's gamma, its latch at the
        # decision, its policy
        return int(a0[best]), (float(g[best]), bool(latched_now[best]), int(pol[best]))
