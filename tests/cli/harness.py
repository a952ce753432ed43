"""The harness of the command-line tests (test_cli.py, test_faults.py): the binary, the
repository and a work folder from the command line, `lbdem(...)` to run the binary, `check`,
and `@case` for one test per function with a fresh folder of its own.

    test_X.py LBDEM REPO_ROOT WORKDIR [--only NAME]
"""
import shutil
import subprocess
import sys
import time
from pathlib import Path

LBDEM, ROOT, WORK = Path(sys.argv[1]).resolve(), Path(sys.argv[2]), Path(sys.argv[3])
ONLY = sys.argv[sys.argv.index("--only") + 1] if "--only" in sys.argv else None
failures = []
passed = 0


def lbdem(*args, expect=None, timeout=600, preexec=None, **kw):
    """Run the binary; with `expect`, fail unless it exits with that code. p.wall: seconds."""
    t = time.monotonic()
    p = subprocess.run([str(LBDEM), *map(str, args)], capture_output=True, text=True,
                       timeout=timeout, preexec_fn=preexec, **kw)
    p.wall = time.monotonic() - t
    if expect is not None and p.returncode != expect:
        raise AssertionError(f"lbdem {' '.join(map(str, args))}: exit {p.returncode}, expected "
                             f"{expect}\nstdout:\n{p.stdout[-2000:]}\nstderr:\n{p.stderr[-2000:]}")
    return p


def check(cond, msg):
    if not cond:
        raise AssertionError(msg)


def case(fn):
    """Run fn(out) now in a fresh WORK/<name> folder (unless --only names another case)."""
    global passed
    if ONLY and fn.__name__ != ONLY:
        return fn
    out = WORK / fn.__name__
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    try:
        fn(out)
        passed += 1
        print(f"[ ok ] {fn.__name__}", flush=True)
    except Exception as e:  # noqa: BLE001 - report every failure
        failures.append(fn.__name__)
        print(f"[FAIL] {fn.__name__}: {e}", flush=True)
    return fn


def finish():
    """The closing line CTest and CI read, and the exit code."""
    print(f"{passed} passed, {len(failures)} failed")
    sys.exit(1 if failures else 0)
