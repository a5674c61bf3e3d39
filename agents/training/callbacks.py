"""What runs inside ``model.learn``: the SB3 logger (progress.csv continued on resume), the
callback (a plain tqdm bar; validation and checkpoints at rollout starts) and :class:`Run`, the
state of a run: validation on the validation scenarios (seed range ``validation-random-v2``),
the best model (``best/``), periodic checkpoints."""

from __future__ import annotations

import csv
import json
import math
import sys
import time
from pathlib import Path

from agents.evaluation import evaluate, summarize
from agents.policies.learned import LearnedPolicy
from agents.training.checkpoint import save_model_files, vecnorm_of, write_checkpoint, write_json


def csv_rows_until(path: Path, step: int | None = None) -> tuple[list[str], list[list[str]]]:
    """Header and the rows of an SB3 progress.csv logged at total_timesteps <= step (every row
    if ``step`` is None); a ValueError naming the file if it is not one (not UTF-8 text, not
    CSV, no ``time/total_timesteps`` column, a row's step not a number)."""
    if not path.is_file():
        return [], []
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (UnicodeDecodeError, csv.Error) as e:
        raise ValueError(f"--resume: {path} is not a progress.csv (not UTF-8 CSV: {e})") from None
    if not rows:
        return [], []
    header, body = rows[0], rows[1:]
    if "time/total_timesteps" not in header:
        raise ValueError(f"--resume: {path} is not a progress.csv (no time/total_timesteps column)")
    col = header.index("time/total_timesteps")
    kept = []
    for line, r in enumerate(body, start=2):
        cell = r[col] if col < len(r) else ""
        try:
            value = float(cell) if cell != "" else None
        except ValueError:
            value = math.nan
        if len(r) > len(header) or (value is not None and not math.isfinite(value)):
            raise ValueError(
                f"--resume: {path} is not a progress.csv (line {line}: time/total_timesteps "
                f"must be a number, got {cell!r}, or {len(r)} cells for {len(header)} columns)"
            )
        if step is None or value is None or value <= step:
            kept.append(r)
    return header, kept


def silent_logger():
    """An SB3 logger that writes nothing and makes no directory.

    Without a logger of its own, ``learn`` configures SB3's default, which makes an empty
    directory ``tempdir/SB3-<date and time>`` on every call and leaves it behind."""
    from stable_baselines3.common.logger import Logger

    return Logger(folder=None, output_formats=[])


def make_logger(out: Path, stdout_every: int, resume_step: int | None, quiet: bool):
    """SB3 logger: csv (continued on resume), stdout (every ``stdout_every`` steps at most),
    tensorboard when installed."""
    from stable_baselines3.common.logger import CSVOutputFormat, HumanOutputFormat, Logger

    class ThrottledStdout(HumanOutputFormat):
        def __init__(self):
            super().__init__(sys.stdout)
            self.last = -(10**18)

        def write(self, key_values, key_excluded, step=0):
            if step - self.last >= stdout_every:
                self.last = step
                super().write(key_values, key_excluded, step)

    path = out / "progress.csv"
    header, rows = csv_rows_until(path, resume_step) if resume_step is not None else ([], [])
    csv_out = CSVOutputFormat(str(path))
    if header:
        w = csv.writer(csv_out.file, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)
        csv_out.file.flush()
        csv_out.keys = list(header)
    formats = [csv_out]
    if not quiet:
        formats.insert(0, ThrottledStdout())
    try:
        import tensorboard  # noqa: F401
        from stable_baselines3.common.logger import TensorBoardOutputFormat

        formats.append(TensorBoardOutputFormat(str(out / "tb")))
    except ImportError:
        pass
    return Logger(folder=str(out), output_formats=formats)


def make_callback(run):
    from stable_baselines3.common.callbacks import BaseCallback

    class RunCallback(BaseCallback):
        """Checkpoints and validation at rollout starts (after each update, any algorithm),
        and a plain tqdm progress bar.  (SB3's ``progress_bar=True`` uses tqdm.rich, whose
        refresh thread took as much CPU as the training itself here: 3.6x the time.)"""

        def _on_training_start(self) -> None:
            self.pbar = None
            if run.progress_bar:
                from agents.progress import progress_bar

                total = int(self.locals.get("total_timesteps", run.args.timesteps))
                self.pbar = progress_bar(
                    total,
                    initial=int(self.model.num_timesteps),
                    unit="step",
                    unit_scale=True,
                    mininterval=1.0 if sys.stderr.isatty() else 30.0,
                )
                self.shown = int(self.model.num_timesteps)

        def _on_step(self) -> bool:
            return True

        def _on_rollout_start(self) -> None:
            if self.pbar is not None:
                self.pbar.update(int(self.model.num_timesteps) - self.shown)
                self.shown = int(self.model.num_timesteps)
            run.on_rollout_start(self.model)

        def _on_training_end(self) -> None:
            if self.pbar is not None:
                self.pbar.update(int(self.model.num_timesteps) - self.shown)
                self.pbar.close()

    return RunCallback()


class Run:
    """The state of one training run: validation, best model, checkpoints."""

    def __init__(
        self, args, hp, base_env, venv, env_kwargs, val_scenarios, state=None, on_validate=None
    ):
        self.on_validate = on_validate
        self.progress_bar = not args.no_progress_bar
        self.args = args
        self.hp = hp
        self.base_env = base_env
        self.venv = venv
        self.env_kwargs = env_kwargs
        self.out = args.out
        self.val_scenarios = val_scenarios
        state = state or {}
        self.best_return = state.get("best_return", -math.inf)
        self.best_step = state.get("best_step", -1)
        self.last_eval = state.get("last_eval", -(10**18))
        self.last_ckpt = state.get("last_ckpt", -(10**18))
        self.history = list(state.get("history", []))
        # the training CPU of the processes before a resume, up to the checkpoint resumed from
        # (a run's records count the CPU that trained its model, not only the last process's)
        self.cpu_before = float(state.get("train_cpu_seconds", 0.0))
        self.cpu_start = time.process_time()
        best_json = self.out / "best" / "best.json"
        if state and best_json.is_file():  # a best model saved after the checkpoint
            try:
                self.best_return = max(
                    self.best_return, json.loads(best_json.read_text())["mean_return"]
                )
            except (ValueError, KeyError, TypeError):
                pass

    def extra(self) -> dict:
        return {
            "best_return": self.best_return,
            "best_step": self.best_step,
            "last_eval": self.last_eval,
            "last_ckpt": self.last_ckpt,
            "history": self.history,
            "train_cpu_seconds": self.train_cpu_seconds(),
        }

    def train_cpu_seconds(self) -> float:
        """The run's training CPU so far: this process's and, resumed, the earlier ones' up to
        the checkpoint (the work between that checkpoint and an interruption is not counted)."""
        return self.cpu_before + time.process_time() - self.cpu_start

    def validate(self, model) -> dict:
        t0 = time.perf_counter()
        policy = LearnedPolicy(model, vecnorm_of(self.venv), self.args.algo)
        recs = evaluate(policy, self.val_scenarios, self.env_kwargs)
        s = summarize(recs)
        step = int(model.num_timesteps)
        self.last_eval = step
        entry = {
            "step": step,
            "mean_return": s["return"],
            "success_rate": s["success_rate"],
            "lock_impulse": s["lock_impulse"],
            "peak_roll_deg": s["peak_roll_deg"],
            "seconds": time.perf_counter() - t0,
        }
        self.history.append(entry)
        model.logger.record("eval/mean_return", s["return"])
        model.logger.record("eval/success_rate", s["success_rate"])
        model.logger.record("eval/lock_impulse", s["lock_impulse"])
        model.logger.record("eval/peak_roll_deg", s["peak_roll_deg"])
        if s["return"] > self.best_return:
            self.best_return = s["return"]
            self.best_step = step
            save_model_files(model, self.venv, self.out / "best")
            write_json(self.out / "best" / "best.json", entry)
        model.logger.record("eval/best_mean_return", self.best_return)
        if self.on_validate is not None:
            self.on_validate(entry)
        return entry

    def checkpoint(self, model) -> None:
        self.last_ckpt = int(model.num_timesteps)
        write_checkpoint(self.out, model, self.venv, self.base_env, self.args.algo, self.extra())

    def on_rollout_start(self, model) -> None:
        step = int(model.num_timesteps)
        if self.args.eval_freq > 0 and step > 0 and step - self.last_eval >= self.args.eval_freq:
            self.validate(model)
        if (
            self.args.checkpoint_freq > 0
            and step > 0
            and step - self.last_ckpt >= self.args.checkpoint_freq
        ):
            self.checkpoint(model)
