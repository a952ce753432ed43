#!/usr/bin/python3
"""CTest test_output_tools: files written by lbdem_io, read back by python VTK through
tools/check_vtk.py, and series.csv plotted by tools/plot_series.py.

usage: test_output_tools.py MAKE_SAMPLE_RUN TOOLS_DIR WORK_DIR"""

import shutil
import subprocess
import sys
from pathlib import Path

make, tools, work = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
shutil.rmtree(work, ignore_errors=True)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def py(script, *args):
    return subprocess.run([sys.executable, str(tools / script), *map(str, args)],
                          capture_output=True, text=True)


for mode in ["good", "nan", "missing"]:
    d = work / mode
    subprocess.run([make, str(d)] + ([] if mode == "good" else [mode]), check=True)
    r = py("check_vtk.py", d)
    print(r.stdout, r.stderr)
    if mode == "good":
        check(r.returncode == 0, f"check_vtk on a good run: exit {r.returncode}")
        check("2 time step(s), 4 file(s) checked, 0 problem(s)" in r.stdout, "summary line")
        check("8x6x1 nodes" in r.stdout, "vti dimensions printed")
        check("density" in r.stdout and "[1000, 1000.05]" in r.stdout, "density range printed")
        check("2 points" in r.stdout, "vtp point count")
    elif mode == "nan":
        check(r.returncode == 1 and "NaN" in r.stderr, f"NaN detected: {r.stderr}")
    else:
        check(r.returncode == 1 and "missing" in r.stderr, f"missing file detected: {r.stderr}")

d = work / "good"
r = py("plot_series.py", d)
check(r.returncode == 0 and (d / "series.png").exists(), f"plot_series: {r.stderr}")
r = py("plot_series.py", d, "--columns", "kinetic_energy", "--logy", "--out", d / "ke.png")
check(r.returncode == 0 and (d / "ke.png").exists(), f"plot_series --columns: {r.stderr}")
r = py("plot_series.py", d, "--columns", "nope")
check(r.returncode == 1 and "nope" in r.stderr, f"unknown column refused: {r.stderr}")

print(f"test_output_tools: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
