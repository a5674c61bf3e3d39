"""One policy from several trained runs: each training deployment taught by a run that completes
it (an experiment of issue 13; README, "What was tried").

Each PPO seed completes a different few of the hard deployments (README, "What the last saves
take"): ten seeds between them complete far more than any one.  This distils that union into a
single network of the same shape, by policy distillation (Rusu et al., "Policy Distillation",
ICLR 2016) with DAgger's data aggregation (Ross, Gordon & Bagnell, "A Reduction of Imitation
Learning and Structured Prediction to No-Regret Online Learning", AISTATS 2011):

1. **Pool.** ``n_plain`` training deployments of the variant's own winds and ``n_corner`` in the
   wind corner that holds the failures (:data:`agents.scenarios.corners.CORNER`'s one side:
   backwind U(0, 15), sidewind U(16.5, 18) m/s; one side is enough, the policies being
   mirror-invariant), on seeds of the training range that train.py
   never uses (:data:`POOL_SEEDS`).
2. **Teachers.** Every teacher (a run's ``best/`` model) runs every pool deployment,
   deterministically; its observations, actions, returns and outcomes are kept (and cached).
3. **Assignment.** The student starts from one teacher, its *init* (network and observation
   statistics).  Each deployment is taught by the init where the init completes it, else by the
   teacher of the highest return among those that complete it (a *patched* deployment), else by
   the init (nothing completes it).
4. **Cloning.** The init's network is trained by cross-entropy on the assigned teachers'
   (observation, action) pairs (Adam, the patched pairs weighted ``patch_weight``); the value
   head is left as it was.
5. **DAgger rounds.** The student runs the pool; every step it takes is labelled by the
   deployment's assigned teacher, on the student's own observation; the pairs join the data and
   the init's network is cloned again on all of it.

The student is a run directory (``model.zip``, ``vecnormalize.pkl``, ``config.json``) that the
benchmark loads as ``ppo:DIR``.  Only training deployments are used: validation and test
scenarios never enter (the teachers' ``best/`` checkpoints were chosen on validation
scenarios, as train.py's are).

    python -m agents.training.distill prepare --teachers "runs/A/ppo_seed*/best" --cache C
    python -m agents.training.distill student --teachers ... --cache C \\
        --init runs/A/ppo_seed0/best --out runs/distill/ppo_seed0
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agents.evaluation import evaluate
from agents.scenarios.corners import CORNER
from agents.scenarios.seeds import pool_base, pool_size
from agents.scenarios.sets import FAMILIES, scenario_digest, scenarios_on_seeds
from agents.training.checkpoint import write_json
from deploy_env import checks
from deploy_env.files import atomic_path, atomic_write, check_outputs

POOL_SEEDS = {"plain": pool_base("distill-plain"), "corner": pool_base("distill-corner")}
"""First seeds of the pool's two parts: the training pools ``distill-plain`` and
``distill-corner`` (:data:`agents.scenarios.seeds.TRAINING_POOLS`, 5e8 + k and 6e8 + k), in the
training range [0, 1e9) and disjoint from train.py's sub-environment seeds and every other pool."""
CORNER_WINDS = CORNER.side(+1)  # backwind (0, 15), sidewind (16.5, 18) m/s: one side
POOL_PART = min(pool_size("distill-plain"), pool_size("distill-corner"))  # seeds per part


def pool_scenarios(n_plain: int, n_corner: int, family: str = "random") -> list[dict]:
    """The pool: ``n_plain`` deployments of the family's winds, then ``n_corner`` corner ones."""
    n_plain = checks.integer("n_plain", n_plain, 0, POOL_PART)
    n_corner = checks.integer("n_corner", n_corner, 0, POOL_PART)
    checks.choice("family", family, sorted(FAMILIES))
    first_plain, first_corner = POOL_SEEDS["plain"], POOL_SEEDS["corner"]
    return scenarios_on_seeds(
        FAMILIES[family].distribution(), range(first_plain, first_plain + n_plain)
    ) + scenarios_on_seeds(CORNER_WINDS, range(first_corner, first_corner + n_corner))


# ------------------------------------------------------------------------------ recording
@dataclass
class Trajectories:
    """Per-step (observation, action) pairs of one policy on a scenario list, deployment by
    deployment: deployment j's steps are rows ``offsets[j]:offsets[j + 1]``."""

    obs: np.ndarray  # (steps, obs_dim) float32, raw (unnormalized)
    act: np.ndarray  # (steps,) int8
    offsets: np.ndarray  # (n + 1,) int64
    returns: np.ndarray  # (n,)
    success: np.ndarray  # (n,) bool

    def rows(self, j: int) -> slice:
        return slice(int(self.offsets[j]), int(self.offsets[j + 1]))

    def save(self, path: Path) -> None:
        with atomic_path(path, "trajectories", suffix=".npz") as tmp:
            np.savez(tmp, **self.__dict__)

    @classmethod
    def load(cls, path: Path) -> Trajectories:
        with np.load(path) as z:
            return cls(**{k: z[k] for k in ("obs", "act", "offsets", "returns", "success")})


class _Recorder:
    """A policy for :func:`agents.evaluation.evaluate` that acts with ``actor`` and records
    every step's observation with a label: the actor's action, or ``labeler(seeds, obs)``."""

    def __init__(self, actor, labeler=None):
        self.actor, self.labeler = actor, labeler
        self.seed_of: dict[int, int] = {}
        self.steps: dict[int, list] = {}

    def begin_episode(self, slot, scenario):
        self.seed_of[int(slot)] = int(scenario["seed"])
        self.steps[int(scenario["seed"])] = []

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        action, _ = self.actor.predict(obs, deterministic=True)
        action = np.asarray(action).reshape(-1)
        slots = np.array(sorted(self.seed_of), dtype=np.int64)
        seeds = [self.seed_of[s] for s in slots]
        labels = action[slots] if self.labeler is None else self.labeler(seeds, obs[slots])
        for s, seed, label in zip(slots, seeds, labels, strict=True):
            self.steps[seed].append((np.array(obs[s], dtype=np.float32), int(label)))
        return action, None


def record(actor, scenarios, labeler=None, env_kwargs=None) -> Trajectories:
    """Run ``actor`` on ``scenarios`` and keep each step's observation and label (the actor's
    deterministic action, or ``labeler``'s for it) up to the deployment's end."""
    rec = _Recorder(actor, labeler)
    records = evaluate(rec, scenarios, env_kwargs)
    obs, act, offsets = [], [], [0]
    for s, r in zip(scenarios, records, strict=True):
        steps = rec.steps[int(s["seed"])][: r["length"]]
        obs += [o for o, _ in steps]
        act += [a for _, a in steps]
        offsets.append(len(act))
    dim = len(obs[0]) if obs else 0
    return Trajectories(
        np.array(obs, dtype=np.float32).reshape(-1, dim),
        np.array(act, dtype=np.int8),
        np.array(offsets, dtype=np.int64),
        np.array([r["return"] for r in records]),
        np.array([r["success"] for r in records], dtype=bool),
    )


def _file_digest(run: Path) -> str:
    h = hashlib.sha256()
    for name in ("model.zip", "vecnormalize.pkl"):
        p = run / name
        h.update(p.read_bytes() if p.is_file() else b"-")
    return h.hexdigest()


def teacher_trajectories(
    run: str, scenarios, cache: Path | None, env_kwargs: dict | None = None
) -> Trajectories:
    """A teacher's trajectories on the pool (under ``env_kwargs``: a variant's parameter
    changes), from ``cache`` if it holds them for these model files, scenarios and environment
    (else recorded and stored there)."""
    from agents.policies.learned import load_policy

    path = None
    if cache is not None:
        text = _file_digest(Path(run)) + scenario_digest(scenarios)
        if env_kwargs:  # the default environment keeps the keys it always had
            text += json.dumps(env_kwargs, sort_keys=True)
        key = hashlib.sha256(text.encode())
        path = Path(cache) / f"{key.hexdigest()[:24]}.npz"
        if path.is_file():
            return Trajectories.load(path)
    traj = record(load_policy(run), scenarios, env_kwargs=env_kwargs)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        traj.save(path)
    return traj


# ------------------------------------------------------------------------------ the student
def assign(returns: np.ndarray, success: np.ndarray, init: int) -> np.ndarray:
    """Each deployment's teacher (rows of ``returns`` / ``success``: teachers): ``init`` where
    it completes or where none does, else the completer of the highest return."""
    returns, success = np.asarray(returns, float), np.asarray(success, bool)
    best_completer = np.where(success, returns, -np.inf).argmax(axis=0)
    return np.where(success[init] | ~success.any(axis=0), init, best_completer)


def assigned_data(trajs: list[Trajectories], teacher: np.ndarray, init: int):
    """The (observation, action, patched) rows of each deployment's assigned teacher."""
    obs, act, patched = [], [], []
    for j, i in enumerate(teacher):
        rows = trajs[i].rows(j)
        obs.append(trajs[i].obs[rows])
        act.append(trajs[i].act[rows])
        patched.append(np.full(rows.stop - rows.start, i != init))
    return np.concatenate(obs), np.concatenate(act).astype(np.int64), np.concatenate(patched)


def clone(policy, obs, act, weight, *, epochs: int, lr: float, batch: int, seed: int) -> list:
    """Train ``policy``'s network (a LearnedPolicy: its observation statistics applied, never
    updated) by weighted cross-entropy on (obs, act); returns the per-epoch mean loss."""
    import torch

    net = policy.model.policy
    x = torch.as_tensor(policy.normalize(obs))
    y = torch.as_tensor(act, dtype=torch.long)
    w = torch.as_tensor(weight, dtype=torch.float32)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    gen = torch.Generator().manual_seed(int(seed))
    losses = []
    net.set_training_mode(True)
    for _ in range(epochs):
        order = torch.randperm(len(y), generator=gen)
        total = 0.0
        for k in range(0, len(y), batch):
            idx = order[k : k + batch]
            _, logp, _ = net.evaluate_actions(x[idx], y[idx])
            loss = -(w[idx] * logp).sum() / w[idx].sum()
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
        losses.append(total / len(y))
    net.set_training_mode(False)
    return losses


def _labeler(teachers: dict, teacher_of: dict):
    """Labels for the student's steps: each deployment's assigned teacher on the observation."""

    def label(seeds, obs):
        who = np.array([teacher_of[s] for s in seeds])
        out = np.empty(len(seeds), dtype=np.int64)
        for i in np.unique(who):
            m = who == i
            a, _ = teachers[int(i)].predict(obs[m], deterministic=True)
            out[m] = np.asarray(a).reshape(-1)
        return out

    return label


INTEGER_SETTINGS = {
    "epochs": (1, 10_000),
    "batch": (1, 10**7),
    "dagger_rounds": (0, 100),
    "seed": (0, 2**31 - 1),
}
"""The cloning's integer settings and their ranges (:func:`check_settings`, the flags)."""
LR_RANGE = (0.0, 1.0)  # open below
PATCH_WEIGHT_RANGE = (0.0, 1e6)


def check_settings(epochs, lr, batch, patch_weight, dagger_rounds, seed) -> tuple:
    """The cloning's settings, checked (a ValueError naming the first bad one)."""
    ints = INTEGER_SETTINGS
    return (
        checks.integer("epochs", epochs, *ints["epochs"]),
        checks.number("lr", lr, *LR_RANGE, lo_open=True),
        checks.integer("batch", batch, *ints["batch"]),
        checks.number("patch_weight", patch_weight, *PATCH_WEIGHT_RANGE),
        checks.integer("dagger_rounds", dagger_rounds, *ints["dagger_rounds"]),
        checks.integer("seed", seed, *ints["seed"]),
    )


def distill(
    teachers: list[str],
    init: str,
    out: Path,
    scenarios: list[dict],
    *,
    cache: Path | None = None,
    epochs: int = 30,
    lr: float = 1e-3,
    batch: int = 2048,
    patch_weight: float = 5.0,
    dagger_rounds: int = 1,
    seed: int = 0,
    env_kwargs: dict | None = None,
    log=print,
) -> dict:
    """Distil ``teachers`` on ``scenarios`` (run under ``env_kwargs``, a variant's parameter
    changes) into a student started from ``init`` (one of the teachers); the student is
    written to ``out``; returns the run's record."""
    import torch

    from agents.policies.learned import load_policy

    epochs, lr, batch, patch_weight, dagger_rounds, seed = check_settings(
        epochs, lr, batch, patch_weight, dagger_rounds, seed
    )
    teachers = [str(t) for t in teachers]
    try:
        init = teacher_named(str(init), teachers)  # the same directory: ./a is a
    except ValueError:
        raise ValueError(f"init must be one of the teachers {teachers}, got {init!r}") from None
    if not scenarios:
        raise ValueError("scenarios: the pool is empty (n_plain + n_corner must be >= 1)")
    torch.manual_seed(int(seed))
    trajs = [teacher_trajectories(t, scenarios, cache, env_kwargs) for t in teachers]
    i0 = teachers.index(init)
    returns = np.array([t.returns for t in trajs])
    success = np.array([t.success for t in trajs])
    teacher = assign(returns, success, i0)
    obs, act, patched = assigned_data(trajs, teacher, i0)
    rec = {
        "teachers": teachers,
        "init": init,
        "pool": len(scenarios),
        "env_kwargs": dict(env_kwargs or {}),
        "init_success": float(success[i0].mean()),
        "union_success": float(success.any(axis=0).mean()),
        "patched": int((teacher != i0).sum()),
        "settings": {
            "epochs": epochs,
            "lr": lr,
            "batch": batch,
            "patch_weight": patch_weight,
            "dagger_rounds": dagger_rounds,
            "seed": seed,
        },
        "rounds": [],
    }
    log(
        f"pool {len(scenarios)}: init completes {rec['init_success']:.4f}, the teachers "
        f"between them {rec['union_success']:.4f}; {rec['patched']} deployments patched"
    )
    teacher_of = {int(s["seed"]): int(i) for s, i in zip(scenarios, teacher, strict=True)}
    labeler = _labeler({int(i): load_policy(teachers[i]) for i in np.unique(teacher)}, teacher_of)
    student = None
    for r in range(dagger_rounds + 1):
        if r > 0:  # DAgger: the student's own observations, labelled by the assigned teachers
            own = record(student, scenarios, labeler, env_kwargs=env_kwargs)
            pm = np.repeat(teacher != i0, np.diff(own.offsets))
            obs = np.concatenate([obs, own.obs])
            act = np.concatenate([act, own.act.astype(np.int64)])
            patched = np.concatenate([patched, pm])
            rec["rounds"][-1]["student_success"] = float(own.success.mean())
        student = load_policy(init)
        losses = clone(
            student,
            obs,
            act,
            np.where(patched, patch_weight, 1.0),
            epochs=epochs,
            lr=lr,
            batch=batch,
            seed=seed + r,
        )
        rec["rounds"].append({"pairs": len(act), "loss": losses[-1]})
        log(f"round {r}: {len(act)} pairs, loss {losses[0]:.4f} -> {losses[-1]:.4f}")
    save_student(student, init, out, rec)
    return rec


def init_config(init: str) -> dict:
    """The init's config.json (its own, or its run's for a ``best/`` model), read and checked
    before any work (ValueError naming the file)."""
    run = Path(init)
    cfg_path = (
        run / "config.json" if (run / "config.json").is_file() else run.parent / "config.json"
    )
    try:
        config = json.loads(cfg_path.read_text())
    except FileNotFoundError:
        raise ValueError(f"--init {init}: no config.json in it or in {run.parent}") from None
    except (OSError, ValueError) as e:
        raise ValueError(f"--init {init}: {cfg_path} is not a run's config.json: {e}") from None
    if not isinstance(config, dict):
        raise ValueError(f"--init {init}: {cfg_path} must hold a JSON object")
    if not (run / "vecnormalize.pkl").is_file():
        raise ValueError(f"--init {init}: no vecnormalize.pkl (the student keeps the init's)")
    return config


def save_student(student, init: str, out: Path, rec: dict) -> None:
    """The student as a run directory: its model, the init's observation statistics, and a
    config.json of the init's (algo, env_kwargs) with the distillation's record; every file
    atomically, the config last."""
    out = Path(out)
    config = init_config(init)
    vecnorm = (Path(init) / "vecnormalize.pkl").read_bytes()
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "model.zip", "--out", suffix=".zip") as tmp:
        student.model.save(tmp)
    atomic_write(out / "vecnormalize.pkl", vecnorm, "--out")
    write_json(out / "config.json", config | {"distillation": rec})


def check_paths(command: str, teachers: list[str], cache, init=None, out=None) -> None:
    """The outputs by the one rule (:func:`deploy_env.files.check_outputs`), before any work:
    the cache and the student's directory are no teacher's, the student's holds no run."""
    from agents.cliutil import check_new_run_dir

    inputs = [("--teachers", t) for t in teachers]
    if command == "student":
        if init is None or out is None:
            raise ValueError("student needs --init (one of the teachers) and --out")
        init = teacher_named(init, teachers)
        inputs = [("--init", init), *inputs, ("--cache", cache)]
        files = [("--out", Path(out) / n) for n in ("model.zip", "vecnormalize.pkl", "config.json")]
        check_outputs(files, inputs, dirs=[("--out", out)])
        check_new_run_dir(out, "--out", "give a new directory for the student")
        init_config(init)
    check_outputs([], [("--teachers", t) for t in teachers], dirs=[("--cache", cache)])


# ------------------------------------------------------------------------------ command line
def _expand(patterns) -> list[str]:
    """The teachers' run directories, each once: a directory named twice (by two patterns, or
    as ``a`` and ``./a``: the same resolved path) is refused."""
    import glob

    runs: list[str] = []
    seen: dict[Path, str] = {}
    for p in patterns:
        found = sorted(glob.glob(p)) if glob.has_magic(p) else ([p] if Path(p).is_dir() else [])
        if not found:
            raise ValueError(f"--teachers: no run directory matches {p!r}")
        for run in found:
            real = Path(run).resolve()
            if real in seen:
                raise ValueError(
                    f"--teachers: {run!r} is the teacher {seen[real]!r} again (the same "
                    "directory); give each teacher once"
                )
            seen[real] = run
            runs.append(run)
    return runs


def teacher_named(init: str, teachers: list[str]) -> str:
    """``--init`` as the teacher it names (the same resolved directory: ``./a/best`` is
    ``a/best``); a ValueError naming the flag if it is none of them."""
    real = Path(init).resolve()
    for t in teachers:
        if Path(t).resolve() == real:
            return t
    raise ValueError(f"--init must be one of the teachers {teachers}, got {init!r}")


def _prepare_one(args):
    import torch

    torch.set_num_threads(1)
    run, scenarios, cache, n_plain, env_kwargs = args
    done = teacher_trajectories(run, scenarios, cache, env_kwargs).success
    return run, done[:n_plain].sum(), n_plain, done[n_plain:].sum(), len(done) - n_plain


def main(argv=None) -> None:
    """The command line: every input and output checked before any work; a bad one is one line
    on stderr (exit status 2); SIGINT / SIGTERM stop the workers (exit status 130 / 143)."""
    import argparse

    from agents.benchmark.executors import process_pool
    from deploy_env.cli import Parser, fail, float_in, int_in, interrupted, sigterm_as_interrupt

    p = Parser(
        prog="python -m agents.training.distill",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "command",
        choices=["prepare", "student"],
        help="prepare: record the teachers into --cache; student: distil one",
    )
    p.add_argument("--teachers", nargs="+", required=True, help="run directories or patterns")
    p.add_argument("--cache", type=Path, required=True, help="directory of the teachers' records")
    p.add_argument(
        "--variant",
        choices=sorted(FAMILIES),
        default="random",
        help="the task of the teachers: its winds for the pool's plain part, its aircraft (random)",
    )
    p.add_argument("--n-plain", type=int_in(0, POOL_PART), default=3000, help="(3000)")
    p.add_argument("--n-corner", type=int_in(0, POOL_PART), default=3000, help="(3000)")
    p.add_argument("--workers", type=int_in(1, 64), default=1, help="prepare: processes")
    p.add_argument("--init", help="student: the teacher it starts from")
    p.add_argument("--out", type=Path, help="student: its run directory (a new one)")
    ints = INTEGER_SETTINGS
    p.add_argument("--epochs", type=int_in(*ints["epochs"]), default=30)
    p.add_argument("--lr", type=float_in(*LR_RANGE, lo_open=True), default=1e-3)
    p.add_argument("--batch", type=int_in(*ints["batch"]), default=2048)
    p.add_argument("--patch-weight", type=float_in(*PATCH_WEIGHT_RANGE), default=5.0)
    p.add_argument("--dagger-rounds", type=int_in(*ints["dagger_rounds"]), default=1)
    p.add_argument("--seed", type=int_in(*ints["seed"]), default=0)
    args = p.parse_args(argv)
    if args.n_plain + args.n_corner < 1:
        raise fail(
            p.prog,
            "--n-plain and --n-corner: the pool needs at least one deployment (their sum must "
            f"be >= 1, each in [0, {POOL_PART}]), got {args.n_plain} and {args.n_corner}",
        )
    try:
        with sigterm_as_interrupt():
            teachers = _expand(args.teachers)
            scenarios = pool_scenarios(args.n_plain, args.n_corner, args.variant)
            env_kwargs = dict(FAMILIES[args.variant].env_kwargs) or None
            check_paths(args.command, teachers, args.cache, args.init, args.out)
            if args.command == "prepare":
                jobs = [(t, scenarios, args.cache, args.n_plain, env_kwargs) for t in teachers]
                with process_pool(min(args.workers, len(jobs))) as ex:
                    for run, a, n, b, m in ex.map(_prepare_one, jobs):
                        print(f"{run}: completes {a} of the {n} plain and {b} of the {m} corner")
                return
            init_config(args.init)
            import torch

            torch.set_num_threads(1)
            rec = distill(
                teachers,
                args.init,
                args.out,
                scenarios,
                cache=args.cache,
                epochs=args.epochs,
                lr=args.lr,
                batch=args.batch,
                patch_weight=args.patch_weight,
                dagger_rounds=args.dagger_rounds,
                seed=args.seed,
                env_kwargs=env_kwargs,
            )
            print(f"{args.out}: {rec['rounds'][-1]['pairs']} pairs; the student as ppo:{args.out}")
    except KeyboardInterrupt as e:
        raise SystemExit(interrupted(p.prog, e, "workers stopped")) from None
    except (ValueError, FileNotFoundError) as e:
        raise fail(p.prog, str(e)) from None


if __name__ == "__main__":
    main()
