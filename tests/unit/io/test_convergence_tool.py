#!/usr/bin/python3
"""CTest test_convergence_tool: tools/convergence.py against fake_lbdem.py.

usage: test_convergence_tool.py CONVERGENCE_PY FAKE_LBDEM WORK_DIR
Checks the table (observed order 2.00 for errors proportional to h^2, in both scalings),
the CSV, the PNG, --from-json, and the non-zero exits for a failed run, a missing metric and
a run that did not complete."""

import csv
import shutil
import subprocess
import sys
from pathlib import Path

tool, fake, work = sys.argv[1], sys.argv[2], Path(sys.argv[3])
shutil.rmtree(work, ignore_errors=True)
work.mkdir(parents=True)
deck = work / "deck.toml"
deck.write_text("# fake deck\n")
failures = []


def run(*extra):
    cmd = [sys.executable, tool, str(deck), "--lbdem", fake, *extra]
    return subprocess.run(cmd, capture_output=True, text=True)


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def table_rows(md):
    lines = [l for l in md.splitlines() if l.startswith("|")]
    return [[c.strip() for c in l.strip("|").split("|")] for l in lines[2:]]


# 1. resolution series, h = 1/N: error = 0.5 h^2 -> order 2
out = work / "res"
r = run("--key", "geometry.n", "--values", "8", "16", "32", "64", "--out", str(out),
        "--threads", "2", "--set", "fluid.tau=0.8")
check(r.returncode == 0, f"resolution series exit 0 (got {r.returncode}: {r.stderr})")
md = (out / "convergence.md").read_text() if (out / "convergence.md").exists() else ""
rows = table_rows(md)
check(len(rows) == 4, f"4 table rows (got {len(rows)})\n{md}")
if len(rows) == 4:
    check(rows[0][0] == "8" and rows[3][0] == "64", "first column holds the values")
    check(rows[0][1] == "64" and rows[3][1] == "4096", "cells = cell_updates / steps")
    check(rows[1][2] == "1600", "steps column")
    check(rows[0][6] == "-", "no order in the first row")
    check(all(row[6] == "2.00" for row in rows[1:]), f"observed order 2.00: {rows}")
    check(rows[0][5] == "7.812e-03", f"error printed: {rows[0][5]}")
check("l2_error" in md, "default metric: first key ending in _error")
with open(out / "convergence.csv") as f:
    data = list(csv.DictReader(f))
check(len(data) == 4 and abs(float(data[2]["order"]) - 2.0) < 1e-12, "CSV order = 2 exactly")
check(all(data[i]["threads"] == "2" for i in range(len(data))), "threads passed through")
png = out / "convergence.png"
check(png.exists() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", "PNG written")
check((out / "run_geometry.n=16" / "run.json").exists(), "run folder named run_K=v")

# 2. --from-json rebuilds the same table without running
(out / "convergence.md").unlink()
r = run("--key", "geometry.n", "--out", str(out), "--from-json", "--threads", "2",
        "--set", "fluid.tau=0.8")
check(r.returncode == 0, f"--from-json exit 0 ({r.stderr})")
md2 = (out / "convergence.md").read_text() if (out / "convergence.md").exists() else ""
check(table_rows(md2) == rows, "--from-json gives the same table")

# 3. time-step series, h = dt (direct), with an extra column
out = work / "dt"
r = run("--key", "dem.dt", "--values", "4e-8", "2e-8", "1e-8", "--scaling", "direct",
        "--columns", "steps_per_contact", "dx", "--x-column", "steps_per_contact",
        "--out", str(out))
check(r.returncode == 0, f"direct series exit 0 ({r.stderr})")
rows = table_rows((out / "convergence.md").read_text()) if r.returncode == 0 else []
check(len(rows) == 3 and all(row[6] == "2.00" for row in rows[1:]), f"direct order 2: {rows}")
check(len(rows) == 3 and rows[0][1] == "-", "cells '-' when cell_updates is 0")
check(len(rows) == 3 and rows[2][7] == "100", f"extra column from results: {rows}")
check(len(rows) == 3 and rows[2][8] == "1e-08", f"extra column from derived: {rows}")
check("rebound_error" in (out / "convergence.md").read_text(), "metric rebound_error")

# 4. failures exit non-zero with a message
r = run("--key", "geometry.n", "--values", "8", "16", "--out", str(work / "f1"),
        "--set", "fake.fail=1")
check(r.returncode != 0 and "failed with exit status 3" in r.stderr, f"failed run: {r.stderr}")
r = run("--key", "geometry.n", "--values", "8", "--out", str(work / "f2"), "--metric", "nope")
check(r.returncode != 0 and "'nope'" in r.stderr, f"missing metric: {r.stderr}")
r = run("--key", "geometry.n", "--values", "8", "--out", str(work / "f3"),
        "--set", "fake.metric=none")
check(r.returncode != 0 and "_error" in r.stderr, f"no *_error metric: {r.stderr}")
r = run("--key", "geometry.n", "--values", "8", "--out", str(work / "f4"),
        "--set", "fake.status=watchdog")
check(r.returncode != 0 and "watchdog" in r.stderr, f"watchdog status: {r.stderr}")
r = subprocess.run([sys.executable, tool, str(deck), "--key", "geometry.n", "--values", "8",
                    "--lbdem", str(work / "no_such_lbdem"), "--out", str(work / "f5")],
                   capture_output=True, text=True)
check(r.returncode != 0 and "not found" in r.stderr, f"missing binary: {r.stderr}")

print(f"test_convergence_tool: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
