"""Train the release-option policy (imitation of the oracle, then RL) and measure it.

Pipeline for one training seed (:func:`train_one`):

1. **Imitation** (``bc``): an MLP (2 x 64, tanh) maps the observations at step ``k`` (10 ms for
   k = 2) to a softmax over the release angles 1, 2, ..., 120 deg, fitted by cross-entropy to the
   oracle's per-scenario choice on the *training* pool (soft targets ``softmax(R / tau)`` over
   the swept returns R, so that near-ties share the mass; the corner draws added to the pool weighted ``w_corner``).
2. **RL fine-tuning**, from the imitation weights:
   ``pg``: the exact policy gradient of the bandit's expected return ``sum_g pi(g | o) R(o, g)``
   (the full-information bandit: every arm's return is in the sweep); or ``ppo``: SB3 PPO on
   :class:`agents.training.release_option.env.ReleaseDecisionEnv` (one decision per episode,
   reward the episode return), the policy network initialised from the imitation weights.
3. **Selection** on the validation pool (other seeds, ``STRONG_WIND``): the checkpoint with the
   highest mean validation return (the option's outcome read from the validation sweep, exact
   for k <= 5: the wings are still below 1 deg at step k).

:func:`measure` runs the chosen policies through :func:`agents.evaluation.evaluate` on a test
set (``strong-v2``, ``random-v2``) next to the best constant gamma (1-deg grid over [0, 120],
chosen on the validation pool) and reports success with Wilson intervals, mean return and the
paired per-scenario return difference with a paired bootstrap interval.

    python -m agents.training.release_option.train --seeds 0-9 --method bc+pg --k 2 --out runs/release_option/bcpg
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from agents import FixedGamma, stats
from agents.evaluation import comparison_row, evaluate
from agents.policies.release_option import MLPChooser, ReleaseOption
from agents.scenarios import load_scenarios
from agents.training.callbacks import silent_logger
from agents.training.release_option.data import (
    CORNER_SEED0,
    FULL_GRID_DEG,
    GRID_DEG,
    early_observations,
    pool,
    sweep,
)
from deploy_env.cli import Parser

METHODS = ("bc", "bc+pg", "bc+ppo", "pg")


# ------------------------------------------------------------------------------ data
def features_of(obs: np.ndarray, feature_steps) -> np.ndarray:
    """(n, len(feature_steps) * d) from early observations (n, KMAX + 1, d)."""
    return np.concatenate([obs[:, s] for s in feature_steps], axis=1).astype(np.float64)


def option_table(data: dict, k: int) -> np.ndarray:
    """Returns of the option's choices GRID_DEG (n, 120) from a FULL_GRID sweep; checks that
    the wings are below the smallest choice at step k (then option(g) = FixedGamma(g))."""
    mean_deg = 0.5 * (data["obs"][:, k, 0] + data["obs"][:, k, 1]) * 120.0
    if mean_deg.max() >= GRID_DEG[0]:
        raise ValueError(f"k = {k}: the wings pass {GRID_DEG[0]} deg by step k; use a smaller k")
    cols = np.searchsorted(data["grid"], GRID_DEG)
    if not np.allclose(data["grid"][cols], GRID_DEG):
        raise ValueError("the sweep's grid does not hold the option's choices")
    return data["returns"][:, cols]


def load_pool(name: str, k: int, feature_steps, observation: str = "sensors", limit=None):
    scen = pool(name, limit)
    data = sweep(scen, FULL_GRID_DEG, name=name if limit is None else f"{name}-{limit}")
    obs = data["obs"]
    if observation != "sensors":
        obs = early_observations(scen, {"observation": observation})
    return {
        "scenarios": scen,
        "X": features_of(obs, feature_steps),
        "R": option_table(data, k),
        "full": data,
        "corner": np.array([s["seed"] >= CORNER_SEED0 for s in scen]),
    }


def load_pools(names, k, feature_steps, observation="sensors", limit=None) -> dict:
    """Several pools (comma-separated names) concatenated."""
    parts = [load_pool(n, k, feature_steps, observation, limit) for n in names.split(",")]
    if len(parts) == 1:
        return parts[0]
    full = {key: np.concatenate([p["full"][key] for p in parts]) for key in ("returns", "success")}
    full["grid"] = parts[0]["full"]["grid"]
    return {
        "scenarios": [s for p in parts for s in p["scenarios"]],
        "X": np.concatenate([p["X"] for p in parts]),
        "R": np.concatenate([p["R"] for p in parts]),
        "full": full,
        "corner": np.concatenate([p["corner"] for p in parts]),
    }


def best_constant(full: dict) -> float:
    """The gamma of the sweep grid with the highest mean return (ties: the smaller gamma)."""
    means = full["returns"].mean(axis=0)
    return float(full["grid"][int(np.argmax(means))])


# ------------------------------------------------------------------------------ training
def _torch():
    import torch

    torch.set_num_threads(1)
    return torch


def _mlp(torch, d_in, d_out, hidden):
    layers, prev = [], d_in
    for h in hidden:
        layers += [torch.nn.Linear(prev, h), torch.nn.Tanh()]
        prev = h
    layers.append(torch.nn.Linear(prev, d_out))
    return torch.nn.Sequential(*layers)


def _chooser(net, mean, scale) -> MLPChooser:
    lin = [m for m in net if hasattr(m, "weight")]
    w = [(m.weight.detach().numpy().T.copy(), m.bias.detach().numpy().copy()) for m in lin]
    return MLPChooser(w, mean, scale)


def val_score(chooser, val) -> tuple[float, float]:
    """Mean return and success on the validation pool, read from its sweep."""
    idx = chooser(val["X"])
    rows = np.arange(len(idx))
    cols = np.searchsorted(val["full"]["grid"], GRID_DEG[idx])
    return float(val["R"][rows, idx].mean()), float(val["full"]["success"][rows, cols].mean())


def train_one(
    train, val, *, seed=0, method="bc+pg", hidden=(64, 64), tau=0.1, w_corner=1.0,
    bc_epochs=300, pg_epochs=300, lr=3e-3, pg_lr=1e-3, ppo_steps=20_000, log=print,
) -> dict:  # fmt: skip
    """One training run; returns the selected chooser and the validation curve."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {list(METHODS)}, got {method!r}")
    torch = _torch()
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    X, R = train["X"], train["R"]
    mean = X.mean(axis=0)
    scale = np.maximum(X.std(axis=0), 1e-6)
    Xt = torch.tensor((X - mean) / scale, dtype=torch.float32)
    Rt = torch.tensor(R, dtype=torch.float32)
    w = np.where(train["corner"], w_corner, 1.0)
    wt = torch.tensor(w / w.mean(), dtype=torch.float32)
    net = _mlp(torch, X.shape[1], R.shape[1], hidden)
    curve, best = [], {"val_return": -np.inf}

    def check(stage, epoch):
        ch = _chooser(net, mean, scale)
        ret, succ = val_score(ch, val)
        curve.append({"stage": stage, "epoch": epoch, "val_return": ret, "val_success": succ})
        if ret > best["val_return"]:
            best.update(val_return=ret, val_success=succ, stage=stage, epoch=epoch, chooser=ch)

    def fit(loss_fn, epochs, lr_, stage, batch=256):
        opt = torch.optim.Adam(net.parameters(), lr=lr_)
        n = Xt.shape[0]
        for ep in range(epochs):
            perm = torch.tensor(rng.permutation(n))
            for b0 in range(0, n, batch):
                i = perm[b0 : b0 + batch]
                loss = loss_fn(net(Xt[i]), Rt[i], wt[i])
                opt.zero_grad()
                loss.backward()
                opt.step()
            if (ep + 1) % 10 == 0:
                check(stage, ep + 1)

    def bc_loss(logits, r, wi):
        target = torch.softmax((r - r.max(dim=1, keepdim=True).values) / tau, dim=1)
        return -(wi * (target * torch.log_softmax(logits, dim=1)).sum(dim=1)).mean()

    def pg_loss(logits, r, wi):  # minus the expected return of the softmax policy
        return -(wi * (torch.softmax(logits, dim=1) * r).sum(dim=1)).mean() / 10.0

    if method != "pg":
        fit(bc_loss, bc_epochs, lr, "bc")
        log(f"    seed {seed} bc: val return {best['val_return']:.4f} "
            f"success {best['val_success']:.4f} (epoch {best['epoch']})")  # fmt: skip
    if method in ("bc+pg", "pg"):
        if method == "bc+pg":
            net.load_state_dict(_net_of(torch, best["chooser"], hidden, X.shape[1], R.shape[1]))
        fit(pg_loss, pg_epochs, pg_lr if method == "bc+pg" else lr, "pg")
    if method == "bc+ppo":
        _ppo_finetune(torch, train, val, best, net, mean, scale, seed, ppo_steps, check, hidden)
    log(f"    seed {seed} {method}: selected {best['stage']} epoch {best['epoch']}, val return "
        f"{best['val_return']:.4f} success {best['val_success']:.4f}")  # fmt: skip
    return {"chooser": best.pop("chooser"), "selected": best, "curve": curve}


def _net_of(torch, chooser, hidden, d_in, d_out):
    net = _mlp(torch, d_in, d_out, hidden)
    lin = [m for m in net if hasattr(m, "weight")]
    for m, (W, b) in zip(lin, chooser.weights, strict=True):
        m.weight.data = torch.tensor(W.T, dtype=torch.float32)
        m.bias.data = torch.tensor(b, dtype=torch.float32)
    return net.state_dict()


def _ppo_finetune(torch, train, val, best, net, mean, scale, seed, steps, check, hidden):
    """SB3 PPO on the one-decision env, its actor initialised from the best imitation net."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.training.release_option.env import ReleaseDecisionEnv

    def make(i):
        def f():
            env = ReleaseDecisionEnv(
                train["scenarios"], GRID_DEG, table=train["R"], features=train["X"],
                standardize=(mean, scale),
            )  # fmt: skip
            env.reset(seed=seed * 1000 + i)
            return env

        return f

    venv = DummyVecEnv([make(i) for i in range(8)])
    model = PPO(
        "MlpPolicy", venv, n_steps=256, batch_size=256, n_epochs=4, learning_rate=1e-4,
        clip_range=0.1, ent_coef=0.0, gamma=1.0, gae_lambda=1.0, seed=seed, device="cpu",
        policy_kwargs={"net_arch": {"pi": list(hidden), "vf": list(hidden)},
                       "activation_fn": torch.nn.Tanh},
    )  # fmt: skip
    pi_lin = [m for m in model.policy.mlp_extractor.policy_net if hasattr(m, "weight")]
    pi_lin.append(model.policy.action_net)
    for m, (W, b) in zip(pi_lin, best["chooser"].weights, strict=True):
        m.weight.data = torch.tensor(W.T, dtype=torch.float32)
        m.bias.data = torch.tensor(b, dtype=torch.float32)
    seq = torch.nn.Sequential(*[x for m in pi_lin for x in (m, torch.nn.Tanh())][:-1])

    class Check(BaseCallback):
        def _on_step(self):
            return True

        def _on_rollout_end(self):
            net.load_state_dict(seq.state_dict())
            check("ppo", self.num_timesteps)

    model.set_logger(silent_logger())  # (SB3's default leaves tempdir/SB3-<date>)
    model.learn(steps, callback=Check())


# ------------------------------------------------------------------------------ measuring
def paired_bootstrap(diff: np.ndarray, reps: int = 10_000, seed: int = 0) -> tuple[float, float]:
    """95 % percentile interval of the mean of per-scenario differences (scenarios resampled;
    ``diff`` (scenarios,) or (runs, scenarios): the runs' mean per scenario is resampled), by
    :func:`agents.stats.paired_difference_interval`."""
    d = np.asarray(diff, dtype=np.float64)
    d = d.mean(axis=0) if d.ndim == 2 else d
    return stats.paired_difference_interval(d, np.zeros(d.size), reps=reps, seed=seed)[1]


def row(name, recs, base=None) -> dict:
    """:func:`agents.evaluation.comparison_row` under this script's keys (its results files)."""
    r = comparison_row(name, recs, base, reps=10_000)
    out = {k: r[k] for k in ("policy", "success_ci")}
    out |= {"success": r["success_rate"], "return": r["mean_return"]}
    if base is not None:
        out |= {"diff": r["delta_return"], "diff_ci": r["delta_ci"]}
        out["p_improvement"] = r["p_improvement"]
    return out


def fmt(r: dict) -> str:
    s = f"{r['policy']:28s} {r['success']:.3f} [{r['success_ci'][0]:.3f}, {r['success_ci'][1]:.3f}]"
    s += f"  return {r['return']:7.3f}"
    if "diff" in r:
        s += f"  diff {r['diff']:+.4f} [{r['diff_ci'][0]:+.4f}, {r['diff_ci'][1]:+.4f}]"
        s += f"  P(impr) {r['p_improvement']:.3f}"
    return s


def measure(
    policies: dict, test: list, gamma_best: float, env_kwargs=None, oracle=None, log=print
) -> dict:
    """Evaluate ``policies`` {name: policy} on ``test`` next to FixedGamma(gamma_best);
    ``oracle``: the test set's sweep (adds the open-loop oracle and the test set's own best
    constant, for reference)."""
    base = evaluate(FixedGamma(gamma_best), test, env_kwargs)
    rows = [row(f"best constant ({gamma_best:g})", base)]
    log(fmt(rows[0]))
    if oracle is not None:
        R, S, grid = oracle["returns"], oracle["success"], oracle["grid"]
        j = int(np.argmax(R.mean(axis=0)))
        b = R.argmax(axis=1)
        rows_ = np.arange(len(b))
        for name, r, sc in (
            ("oracle (1 deg, open loop)", R[rows_, b], S[rows_, b]),
            (f"constant {grid[j]:g} (best on test)", R[:, j], S[:, j]),
        ):
            recs = [{"return": float(x), "success": bool(y)} for x, y in zip(r, sc, strict=True)]
            rows.append(row(name, recs, base))
            log(fmt(rows[-1]))
    per = {}
    for name, pol in policies.items():
        recs = evaluate(pol, test, env_kwargs)
        per[name] = recs
        rows.append(row(name, recs, base))
        log(fmt(rows[-1]))
    if len(per) > 1:
        ret = np.array([[r["return"] for r in recs] for recs in per.values()])
        succ = np.array([[r["success"] for r in recs] for recs in per.values()], dtype=float)
        base_ret = np.array([r["return"] for r in base])[None, :]
        d = ret - base_ret
        pooled = {
            "policy": f"pooled ({len(per)} seeds)",
            "success": float(succ.mean()),
            "success_ci": list(paired_bootstrap(succ - 0.0)),
            "success_min_max": [float(succ.mean(1).min()), float(succ.mean(1).max())],
            "return": float(ret.mean()),
            "diff": float(d.mean()),
            "diff_ci": list(paired_bootstrap(d)),
            "p_improvement": stats.probability_of_improvement(ret, base_ret),
        }
        rows.append(pooled)
        log(fmt(pooled) + f"  (seed success {pooled['success_min_max'][0]:.3f} .. "
            f"{pooled['success_min_max'][1]:.3f}; success CI: scenario bootstrap)")  # fmt: skip
    return {"rows": rows, "gamma_best": gamma_best}


# ------------------------------------------------------------------------------ CLI
def _seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(x) for x in text.split(",")]


def train_all(args, env_kwargs) -> tuple[dict, list]:
    t0 = time.time()
    steps = tuple(args.feature_steps or [args.k])
    train = load_pools(args.train_pools, args.k, steps, args.observation, args.limit)
    if args.train_fraction < 1.0:
        n = len(train["R"])
        keep = np.sort(np.random.default_rng(0).permutation(n)[: int(args.train_fraction * n)])
        train = dict(train, X=train["X"][keep], R=train["R"][keep], corner=train["corner"][keep],
                     scenarios=[train["scenarios"][i] for i in keep])  # fmt: skip
    val = load_pools(args.val_pools, args.k, steps, args.observation, args.limit)
    print(f"data ready ({time.time() - t0:.0f} s): train {len(train['R'])}, val {len(val['R'])}")
    obs_dim = train["X"].shape[1] // len(steps)
    args.out.mkdir(parents=True, exist_ok=True)
    policies, runs = {}, []
    for seed in args.seeds:
        t = time.time()
        res = train_one(
            train, val, seed=seed, method=args.method, hidden=tuple(args.hidden), tau=args.tau,
            w_corner=args.w_corner, bc_epochs=args.bc_epochs, pg_epochs=args.pg_epochs,
            ppo_steps=args.ppo_steps,
        )  # fmt: skip
        pol = ReleaseOption(res["chooser"], GRID_DEG, args.k, steps, obs_dim)
        pol.save(args.out / f"seed{seed}.json")
        policies[f"{args.method} seed {seed}"] = pol
        runs.append({"seed": seed, "seconds": time.time() - t, **res["selected"]})
        print(f"    seed {seed}: {time.time() - t:.1f} s")
    return policies, runs


def main(argv=None) -> dict:
    ap = Parser(
        prog="python -m agents.training.release_option.train",
        description=__doc__.split("\n\n")[0],
    )
    ap.add_argument("--report", nargs="+", type=Path, help="print a table of results files")
    ap.add_argument("--seeds", type=_seeds, default=[0])
    ap.add_argument("--method", choices=METHODS, default="bc+pg")
    ap.add_argument("--k", type=int, default=2, help="decision step (control steps, <= 5)")
    ap.add_argument("--feature-steps", type=_seeds, default=None, help="default: k")
    ap.add_argument(
        "--observation", choices=("sensors", "privileged", "avionics"), default="sensors"
    )
    ap.add_argument("--tau", type=float, default=0.1)
    ap.add_argument(
        "--w-corner",
        type=float,
        default=1.0,
        help="loss weight of the corner draws added to the training pool (0: none)",
    )
    ap.add_argument("--hidden", type=_seeds, default=[64, 64])
    ap.add_argument("--bc-epochs", type=int, default=300)
    ap.add_argument("--pg-epochs", type=int, default=300)
    ap.add_argument("--ppo-steps", type=int, default=20_000)
    ap.add_argument("--test", default="strong-v2,random-v2")
    ap.add_argument("--train-pools", default="train", help="training pools (comma-separated)")
    ap.add_argument("--val-pools", default="val", help="model-selection pools (comma-separated)")
    ap.add_argument("--train-fraction", type=float, default=1.0, help="a random part of it")
    ap.add_argument("--measure-only", action="store_true", help="measure --out's policies")
    ap.add_argument("--oracle", default="", help="test sets to sweep (cached) for the oracle")
    ap.add_argument("--limit", type=int, default=None, help="first N of each pool (quick runs)")
    ap.add_argument("--test-limit", type=int, default=None)
    ap.add_argument("--out", type=Path, default=Path("runs/release_option/default"))
    args = ap.parse_args(argv)
    if args.report:
        print(report(args.report))
        return {}
    t0 = time.time()
    env_kwargs = {"observation": args.observation} if args.observation != "sensors" else None
    if args.measure_only:  # the policies of an earlier run, measured again (e.g. another model)
        policies = {
            f"{args.method} seed {seed}": ReleaseOption.load(args.out / f"seed{seed}.json")
            for seed in args.seeds
        }
        prev = args.out / "results.json"
        runs = json.loads(prev.read_text())["runs"] if prev.is_file() else []
    else:
        policies, runs = train_all(args, env_kwargs)
    out = {"args": {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
           "runs": runs, "tests": {}}  # fmt: skip
    for name in args.test.split(","):
        if not name:
            continue
        test = load_scenarios(name)[: args.test_limit]
        vname = "val-random" if name.startswith("random") else "val"
        vfull = sweep(pool(vname, args.limit), FULL_GRID_DEG,
                      name=vname if args.limit is None else f"{vname}-{args.limit}")  # fmt: skip
        g = best_constant(vfull)
        print(f"{name} ({len(test)} scenarios; best constant chosen on {vname}: {g:g} deg)")
        orc = None
        if name in args.oracle.split(","):
            orc = sweep(
                test, FULL_GRID_DEG, name=f"{name}-{args.test_limit}" if args.test_limit else name
            )
        out["tests"][name] = measure(policies, test, g, env_kwargs, orc)
    out["seconds"] = time.time() - t0
    path = args.out / ("results_remeasured.json" if args.measure_only else "results.json")
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path} ({out['seconds']:.0f} s)")
    return out


def report(paths) -> str:
    """A markdown table of the pooled rows (and the reference rows) of results files."""
    lines = [
        "| run | test | policy | success [95 % CI] | per-seed success | return "
        "| paired diff vs best constant [95 % CI] | P(impr) | train s/seed |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for p in paths:
        d = json.loads(Path(p).read_text())
        secs = np.mean([r["seconds"] for r in d["runs"]])
        for test, t in d["tests"].items():
            seed_rows = [r for r in t["rows"] if r["policy"].startswith(tuple(METHODS))]
            low = min((r["success_ci"][0] for r in seed_rows), default=float("nan"))
            for r in t["rows"]:
                if r["policy"].startswith(tuple(METHODS)) and len(d["runs"]) > 1:
                    continue  # the per-seed rows: summarised by the pooled one
                ci = r["success_ci"]
                mm = r.get("success_min_max")
                per = f"{mm[0]:.3f} .. {mm[1]:.3f} (Wilson low >= {low:.3f})" if mm else "-"
                diff = (
                    f"{r['diff']:+.4f} [{r['diff_ci'][0]:+.4f}, {r['diff_ci'][1]:+.4f}]"
                    if "diff" in r
                    else "-"
                )
                poi = f"{r['p_improvement']:.3f}" if "p_improvement" in r else "-"
                lines.append(
                    f"| {Path(p).parent.name} | {test} | {r['policy']} | {r['success']:.3f} "
                    f"[{ci[0]:.3f}, {ci[1]:.3f}] | {per} | {r['return']:.3f} | {diff} | {poi} "
                    f"| {secs:.0f} |"
                )
    return "\n".join(lines)


if __name__ == "__main__":
    main()
