"""The one rule of every command's outputs (deploy_env.files.check_outputs): each output path set
to one of the command's inputs, to a symbolic link and to a directory (or, for an output
directory, to a file) is refused with one line and exit status 2 before any work, and no file
changes: every entry of the scratch directory keeps its bytes (sha256; a link its target) and
its mtime."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest
from test_cli_bad_input import (
    TINY_TRAIN,
    Refused,
    _scratch,
    bench,
    distill,
    experiment,
    headroom,
    plots,
    results_doc,
    run_cli,
    script,
    train,
)


def tree_state(root: Path) -> dict:
    """sha256 (a link: its target's path) and mtime of every entry below ``root``."""
    out = {}
    for p in sorted(root.rglob("*")):
        st = os.lstat(p)
        if p.is_symlink():
            data = "-> " + os.readlink(p)
        elif p.is_file():
            data = hashlib.sha256(p.read_bytes()).hexdigest()
        else:
            data = "dir"
        out[str(p.relative_to(root))] = (data, st.st_mtime_ns)
    return out


def _place(root: Path, kind: str, inp: Path, name: str = "out.x") -> Path:
    """An output path of ``kind``: the input itself, a link to a file, or a directory."""
    if kind == "input":
        return inp
    if kind == "symlink":
        (root / "target.x").write_text("keep\n")
        os.symlink(root / "target.x", root / name)
        return root / name
    (root / name).mkdir()
    (root / name / "inside.x").write_text("keep\n")
    return root / name


def _place_dir(root: Path, kind: str, inp: Path) -> Path:
    """An output directory of ``kind``: the input, a link to a directory, or a file."""
    if kind == "input":
        return inp
    if kind == "symlink":
        (root / "real").mkdir()
        os.symlink(root / "real", root / "linked")
        return root / "linked"
    (root / "afile").write_text("keep\n")
    return root / "afile"


def _scenarios(root: Path) -> Path:
    p = root / "s.json"
    p.write_text('[{"seed": 1, "wind": [0, 3, 0]}, {"seed": 2, "wind": [0, 5, 0]}]\n')
    return p


def _results(root: Path) -> Path:
    import json

    p = root / "r.json"
    p.write_text(json.dumps(results_doc()))
    return p


def _teacher(root: Path) -> Path:
    d = root / "teacher"
    d.mkdir()
    for f in ("config.json", "model.zip", "vecnormalize.pkl"):
        (d / f).write_text("{}\n")
    return d


# each case builds its files in ``root`` and returns the command line to run on them
def bench_case(flag):
    def build(root, kind):
        scen = _scenarios(root)
        out = _place(root, kind, scen) if flag != "--plots" else _place_dir(root, kind, scen)
        argv = ["--policies", "fixed:0", "--scenarios", str(scen), flag, str(out)]
        if flag != "--json":
            argv += ["--json", str(root / "new.json")]
        return lambda: bench(*argv)

    return build


def headroom_case(flag):
    def build(root, kind):
        release = root / "release.json"
        release.write_text("{}\n")
        out = _place(root, kind, release)
        return lambda: headroom("--policies", f"release:{release}", flag, str(out))

    return build


def plots_case(root, kind):
    res = _results(root)
    if kind == "input":  # a figure's path is the results file
        res = res.rename(root / "best_gamma.png")
        return lambda: plots(str(res), str(root))
    if kind == "directory":  # a figure's path is a directory
        (root / "figs" / "best_gamma.png").mkdir(parents=True)
        return lambda: plots(str(res), str(root / "figs"))
    linked = _place_dir(root, "symlink", res)
    return lambda: plots(str(res), str(linked))


def distill_prepare_case(root, kind):
    t = _teacher(root)
    cache = _place_dir(root, kind, t)
    return lambda: distill("prepare", "--teachers", str(t), "--cache", str(cache))


def distill_student_case(root, kind):
    t = _teacher(root)
    out = _place_dir(root, kind, t)
    argv = ["student", "--teachers", str(t), "--init", str(t), "--out", str(out)]
    return lambda: distill(*argv, "--cache", str(root / "cache"))


def train_case(root, kind):
    out = root / "run"
    out.mkdir()
    argv = ["--out", str(out), *TINY_TRAIN]
    if kind == "input":  # the --conf-file is one of the run's outputs
        conf = out / "results.json"
        conf.write_text("deploy_env/WingDeploy-v2: {n_envs: 2, n_timesteps: 128, policy: M}\n")
        argv += ["--conf-file", str(conf)]
    elif kind == "symlink":  # a file of the run a link
        (root / "elsewhere.csv").write_text("keep\n")
        os.symlink(root / "elsewhere.csv", out / "progress.csv")
    else:  # a file of the run a directory
        (out / "config.json").mkdir()
    return lambda: train(*argv)


def tune_case(root, kind):
    if kind == "input":  # the study's journal is one of its outputs
        out = root / "study"
        out.mkdir()
        (out / "trials.csv").write_text("keep\n")
        return lambda: script("tune", "--out", str(out), "--storage", str(out / "trials.csv"))
    out = _place_dir(root, kind, root)
    return lambda: script("tune", "--out", str(out))


def _below_a_link(root: Path, name: str) -> Path:
    """For a command that reads no file, its "input" case: a path in a linked directory."""
    (root / "real").mkdir()
    os.symlink(root / "real", root / "linkdir")
    return root / "linkdir" / name


def file_script_case(name, extra=(), run=script):
    def build(root, kind):
        target = _below_a_link(root, "out.x") if kind == "input" else _place(root, kind, root)
        return lambda: run(name, "--out", str(target), *extra)

    return build


def figures_case(root, kind):
    from deploy_env.paper import figures

    out = _below_a_link(root, "figs") if kind == "input" else _place_dir(root, kind, root)
    return lambda: run_cli(figures.main, ["--quick", "--out", str(out)])


CASES = {
    **{f"benchmark {f}": bench_case(f) for f in ("--json", "--csv", "--episodes-csv")},
    **{f"benchmark {f}": bench_case(f) for f in ("--markdown", "--plots")},
    "headroom --json": headroom_case("--json"),
    "headroom --markdown": headroom_case("--markdown"),
    "plots DIR": plots_case,
    "distill prepare --cache": distill_prepare_case,
    "distill student --out": distill_student_case,
    "train.py --out": train_case,
    "scripts/tune.py --out": tune_case,
    "experiments/wind_rule.py --out": file_script_case("wind_rule", run=experiment),
    "scripts/soak.py --out": file_script_case("soak", ("--steps", "1")),
    "scripts/make_readme_picture.py --out": file_script_case("make_readme_picture"),
    "scripts/make_transmission_fixture.py --out": file_script_case("make_transmission_fixture"),
    "scripts/bad_input_table.py --out": file_script_case("bad_input_table"),
    "figures --out": figures_case,
}


@pytest.mark.parametrize("kind", ["input", "symlink", "directory"])
@pytest.mark.parametrize("command", sorted(CASES))
def test_output_on_an_input_a_link_or_a_directory_is_refused_and_nothing_changes(command, kind):
    root = _scratch()
    call = CASES[command](root, kind)
    before = tree_state(root)
    with pytest.raises(Refused) as err:
        call()
    text = str(err.value)
    assert err.value.code == 2 and "\n" not in text and "Traceback" not in text, text
    assert tree_state(root) == before, (command, kind, text)
