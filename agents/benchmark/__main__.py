import signal

from agents.lazy import starting

with starting("python -m agents.benchmark"):  # a signal while numba and the modules load
    from agents.benchmark.cli import PROG, main
    from deploy_env.cli import run as run_command

    code = run_command(main, prog=PROG)  # its own handlers from here
# exiting: a second SIGINT (``timeout`` signals the process, then its process group) must not
# break the interpreter's clean-up (multiprocessing joins its stopped workers at exit)
for s in (signal.SIGINT, signal.SIGTERM):
    signal.signal(s, signal.SIG_IGN)
raise SystemExit(code)
