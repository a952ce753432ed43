#!/usr/bin/python3
"""CTest test_csv_columns: short real runs of lbdem, one per module combination, and every CSV
header they write compared with tools/csv_columns.json (the definition tools/paper_report.py
reads its column names from), every series.csv column looked up in docs/series.md's table and
every analysis table's column in docs/analysis.md.
A column renamed in the code, in the definition or in the doc fails here.

usage: test_csv_columns.py LBDEM SOURCE_DIR WORK_DIR"""

import re
import shutil
import subprocess
import sys
from pathlib import Path

sys.dont_write_bytecode = True  # no __pycache__ in the source tree

lbdem, root, work = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
sys.path.insert(0, str(root / "tools"))
import csv_columns as cc  # noqa: E402

shutil.rmtree(work, ignore_errors=True)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def header(path):
    with open(path) as f:
        for line in f:
            if not line.startswith("#"):
                return line.strip().split(",")
    return []


ANALYSIS = ["aggregates.csv", "crossings.csv", "pressure.csv", "fluid_profile.csv"]
# (name, deck, --set overrides, series.csv groups, profiles.csv variant or None: no analysis)
CASES = [
    ("fluid_only", "inputs/poiseuille_2d.toml", ["simulation.steps=20"], ["fluid"], None),
    ("dem_only", "inputs/dem_box_agglomeration.toml", ["simulation.steps=20"], ["particles"], None),
    ("one_way_analysis_2d", "inputs/paper/quick/2d_A1.toml",
     ["simulation.steps=40", "analysis.crossing_events=true"],
     ["particles", "particles_injection", "fluid", "analysis"], "slab_one_way"),
    ("two_way_3d", "inputs/pipe_twoway_3d.toml", ["simulation.steps=3"],
     ["particles", "coupling_two_way", "fluid"], None),
    ("two_way_analysis_3d", "inputs/paper/quick/3d_D1.toml", ["simulation.steps=2"],
     ["particles", "particles_injection", "coupling_two_way", "fluid", "analysis"],
     "slab_two_way"),
    ("one_way_radial_3d", "inputs/paper/quick/3d_A1.toml",
     ["simulation.steps=2", "analysis.profile_mode=radial"],
     ["particles", "particles_injection", "fluid", "analysis"], "radial_one_way"),
]

doc = (root / "docs/series.md").read_text()
documented = set(re.findall(r"^\| `([A-Za-z0-9_]+)` \|", doc, re.M))
check(documented, "docs/series.md has a table of `column` rows")
defined = set(cc.all_columns("series.csv"))
check(documented == defined,
      f"docs/series.md's table and tools/csv_columns.json list the same series.csv columns "
      f"(only in the doc: {sorted(documented - defined)}, only in the json: "
      f"{sorted(defined - documented)})")

# docs/analysis.md: each analysis table's section lists every column of the definition
adoc = (root / "docs/analysis.md").read_text()
for t in ANALYSIS + ["profiles.csv", "crossing_events.csv"]:
    m = re.search(rf"^## {re.escape(t)}(.*?)(?=^## |\Z)", adoc, re.M | re.S)
    check(m, f"docs/analysis.md has a section '## {t}'")
    if not m:
        continue
    cells = " ".join(re.findall(r"^\| ([^|]+) \|", m.group(1), re.M))
    names = set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", cells))
    lacking = [c for c in cc.all_columns(t) if c not in names]
    check(not lacking, f"docs/analysis.md's {t} table lacks {lacking}")

seen = set()
for name, deck, sets, groups, profiles in CASES:
    out = work / name
    cmd = [lbdem, "run", str(root / deck), "--out", str(out), "--quiet", "--threads", "2"]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True)
    check(p.returncode == 0, f"{name}: lbdem run exit {p.returncode}: {p.stderr[-800:]}")
    if p.returncode != 0:
        continue
    got = header(out / "series.csv")
    seen |= set(got)
    check(got == cc.series_columns(groups),
          f"{name}: series.csv header {got} != csv_columns.json {cc.series_columns(groups)}")
    missing = [c for c in got if c not in documented]
    check(not missing, f"{name}: series.csv columns missing from docs/series.md: {missing}")
    csvs = sorted(f.name for f in out.glob("*.csv"))
    unknown = [f for f in csvs if f not in cc.tables()]
    check(not unknown, f"{name}: CSV files with no definition in csv_columns.json: {unknown}")
    if profiles is None:
        check(csvs == ["series.csv"], f"{name}: only series.csv expected, got {csvs}")
        continue
    for t in ANALYSIS:
        check((out / t).exists(), f"{name}: {t} written")
        if (out / t).exists():
            check(header(out / t) == cc.columns(t),
                  f"{name}: {t} header {header(out / t)} != csv_columns.json {cc.columns(t)}")
    if (out / "crossing_events.csv").exists():  # (analysis.crossing_events = true)
        check(header(out / "crossing_events.csv") == cc.columns("crossing_events.csv"),
              f"{name}: crossing_events.csv header {header(out / 'crossing_events.csv')} != "
              f"csv_columns.json {cc.columns('crossing_events.csv')}")
    check(header(out / "profiles.csv") == cc.columns("profiles.csv", profiles),
          f"{name}: profiles.csv header {header(out / 'profiles.csv')} != csv_columns.json "
          f"{profiles} {cc.columns('profiles.csv', profiles)}")

check(seen == defined, f"every series.csv column of the definition seen in a run "
      f"(never written: {sorted(defined - seen)})")

print(f"test_csv_columns: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
