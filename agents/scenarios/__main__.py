"""``python -m agents.scenarios [--write | --check]``: regenerate / compare the shipped sets."""

from __future__ import annotations

from agents.scenarios.files import stale_shipped, write_shipped
from agents.scenarios.sets import SCENARIO_SETS, generate
from deploy_env.cli import Parser, run


def main(argv=None) -> int:
    ap = Parser(
        prog="python -m agents.scenarios",
        description="Regenerate (--write) or compare (--check, the default) the JSON copies of "
        "the shipped scenario sets in agents/scenarios/data/.",
    )
    ap.add_argument("--write", action="store_true", help="rewrite agents/scenarios/data/*.json")
    ap.add_argument("--check", action="store_true", help="compare the JSON copies (exit 1 if not)")
    args = ap.parse_args(argv)
    if args.write:
        for p in write_shipped():
            print(f"wrote {p}")
    bad = stale_shipped()
    for name in SCENARIO_SETS:
        s = generate(name)
        state = "differs" if name in bad else "ok"
        print(f"{name:22s} v{s.version}  {len(s):5d} scenarios  {s.digest[:12]}  {state}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(run(main, prog="python -m agents.scenarios"))
