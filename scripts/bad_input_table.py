"""Regenerate docs/bad_input.md from the real error messages of every BAD_INPUT_CASES list.

    PYTHONPATH=. python scripts/bad_input_table.py [--out docs/bad_input.md] [--check]

(from the repository's root: the experiments' rows import ``experiments``, as the tests do under
pytest from the root).

Each ``tests/test_*.py`` that defines a module-level ``BAD_INPUT_CASES`` contributes its rows:
``(what, call, exception type, regex)``; ``call()`` must raise the exception, and the table shows
its message (the test of that file checks the regex, one test per row).  A module that also
defines ``BAD_INPUT_COMMANDS`` (command names, the prefixes of its rows' ``what``) has its rows
in a section per command, in that order (a row of no listed command under "other").  Test modules are
imported by pytest's own collection (so their imports of each other work as under pytest).
A row whose call raises nothing, or something else, is an error (exit status 1).  ``--check``
compares instead of writing (exit 1 if the file is stale).
"""

from __future__ import annotations

import ast
import contextlib
import io
import re
import sys
import tempfile
from pathlib import Path

from deploy_env import cli
from deploy_env.files import atomic_write

ROOT = Path(__file__).resolve().parents[1]
NAME = "BAD_INPUT_CASES"
COMMANDS = "BAD_INPUT_COMMANDS"


def _defines_cases(path: Path) -> bool:
    tree = ast.parse(path.read_text())
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else []
        if isinstance(node, ast.AnnAssign | ast.AugAssign):
            targets = [node.target]
        if any(isinstance(t, ast.Name) and t.id == NAME for t in targets):
            return True
    return False


def collect_cases(tests_dir: Path = ROOT / "tests") -> dict[str, list]:
    """{test file name: its BAD_INPUT_CASES}, the modules imported by pytest's collection;
    the rows of a module with BAD_INPUT_COMMANDS as {command: rows} (:func:`by_command`)."""
    import pytest

    files = sorted(p for p in tests_dir.glob("test_*.py") if _defines_cases(p))
    modules = {}

    class _Grab:
        def pytest_collection_modifyitems(self, items):
            for item in items:
                mod = getattr(item, "module", None)
                if mod is not None and hasattr(mod, NAME):
                    cases = getattr(mod, NAME)
                    if hasattr(mod, COMMANDS):
                        cases = by_command(cases, getattr(mod, COMMANDS))
                    modules[Path(mod.__file__).name] = cases

    with contextlib.redirect_stdout(io.StringIO()):
        code = pytest.main(
            ["--collect-only", "-q", "-p", "no:cacheprovider", *map(str, files)],
            plugins=[_Grab()],
        )
    if code not in (0, 5):
        raise ValueError(f"collecting {', '.join(f.name for f in files)} failed (pytest {code})")
    return {name: modules[name] for name in sorted(modules)}


def by_command(cases: list, commands) -> dict[str, list]:
    """The rows grouped by command: each under the longest of ``commands`` that its ``what``
    starts with (in the order of ``commands``), else under "other"."""
    groups: dict[str, list] = {c: [] for c in commands}
    for case in cases:
        match = [c for c in commands if case[0].startswith(c)]
        groups.setdefault(max(match, key=len) if match else "other", []).append(case)
    return {c: rows for c, rows in groups.items() if rows}


_TMP = re.compile(re.escape(tempfile.gettempdir()) + r"/[^/\s:]+")


def _cell(text: str) -> str:
    """One table cell: one line, pipes escaped, temporary directories as <tmp> (so that the
    table is the same at every run)."""
    return _TMP.sub("<tmp>", " ".join(str(text).split())).replace("|", "\\|")


COMMAND_LINE_KINDS = {"Refused", "CommandError"}
"""The test files' names for a command line's refusal (its exit status and stderr line)."""


def _kinds_text(kinds: set) -> str:
    """```A`, `B` or `C``` of the error types' names, sorted."""
    names = [f"`{k}`" for k in sorted(kinds)]
    return ", ".join(names[:-1]) + " or " + names[-1] if len(names) > 1 else "".join(names)


def table(cases: dict[str, list]) -> tuple[str, int]:
    """The markdown document and the number of rows; ValueError if a row is not refused."""
    rows, count, kinds = [], 0, set()
    sections = []
    for name, items in cases.items():
        if isinstance(items, dict):
            sections += [(f"## {name}", [])]
            sections += [(f"### {command}", rows_) for command, rows_ in items.items()]
        else:
            sections.append((f"## {name}", items))
    for heading, items in sections:
        rows += ["", heading]
        if not items:
            continue
        rows += ["", "| input | error | message |", "|---|---|---|"]
        for what, call, exc, _pattern in items:
            try:
                call()
            except exc as err:
                rows.append(f"| {_cell(what)} | `{type(err).__name__}` | {_cell(err)} |")
                count += 1
                kinds.add(type(err).__name__)
            except Exception as err:  # noqa: BLE001  (reported, not hidden)
                raise ValueError(
                    f"{heading}: {what!r} raised {type(err).__name__}, not {exc.__name__}: {err}"
                ) from None
            else:
                raise ValueError(f"{heading}: {what!r} was accepted (no {exc.__name__} raised)")
    head = [
        "# Bad input and its messages",
        "",
        "Generated by `PYTHONPATH=. python scripts/bad_input_table.py` from every module-level",
        f"`{NAME}` list in `tests/test_*.py`; each row is also a test of its file (the message",
        "must name the value and its allowed range). Every row below is an input that is refused.",
    ]
    foot = [
        "",
        "## Count",
        "",
        f"{count} bad inputs over {len(cases)} test files, all {count} refused with the message "
        f"shown: the library raises {_kinds_text(kinds - COMMAND_LINE_KINDS)} naming the "
        "argument; a command line (the tests' "
        f"{_kinds_text(kinds & COMMAND_LINE_KINDS)}) prints one line on stderr and exits "
        "with status 2.",
    ]
    return "\n".join(head + rows + foot) + "\n", count


def main(argv=None) -> int:
    ap = cli.Parser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=cli.output_file, default=ROOT / "docs" / "bad_input.md")
    ap.add_argument("--check", action="store_true", help="compare with --out, write nothing")
    args = ap.parse_args(argv)
    try:
        text, count = table(collect_cases())
    except ValueError as e:
        print(f"bad_input_table.py: {e}", file=sys.stderr)
        return 1
    if args.check:
        same = args.out.exists() and args.out.read_text() == text
        print(f"{args.out}: {'up to date' if same else 'stale'} ({count} rows)")
        return 0 if same else 1
    atomic_write(args.out, text)
    print(f"wrote {args.out}: {count} rows")
    return 0


if __name__ == "__main__":
    raise SystemExit(cli.run(main))
