#!/usr/bin/python3
"""CTest test_interval_study: tools/interval_study.py --report-only on a synthetic run tree
(run.json, pressure.csv and series.csv with the headers lbdem writes) whose values are known:
a row per interval, D.1's Δp over the clean pipe (run once, at interval 1) and ⟨v_x⟩/U against
interval 1, the second-half means, the largest momentum defect over the largest force, the
coupling's share of the wall time, a run the watchdog stopped reads as stopped, and the block
lands between its markers in the page.

usage: test_interval_study.py TOOLS_DIR WORK_DIR"""
import json
import shutil
import sys
from pathlib import Path

sys.dont_write_bytecode = True
tools, work = Path(sys.argv[1]).resolve(), Path(sys.argv[2])
sys.path.insert(0, str(tools))
import interval_study as st  # noqa: E402
from tau_study import U  # noqa: E402  (the D.1 mean velocity of both tools)

shutil.rmtree(work, ignore_errors=True)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def run_dir(case, m, status="completed", results=None, dp=None, vx=None, defect=(0, 1),
            end=0.02, wall=100.0):
    d = work / "out" / case / f"m{m}"
    d.mkdir(parents=True)
    res = {"coupling_wall_s": 0.5 * wall}
    res.update(results or {})
    (d / "run.json").write_text(json.dumps({
        "status": status, "resolved": {"simulation.end_time": end},
        "derived": {"density variation": {"value": 0.009}},
        "results": res, "timings": {"steps": round(2000 / m), "wall_s": wall, "dt": 1e-5 * m}}))
    if dp is not None:  # early half 9.9 (must be ignored), late half the value
        rows = ["time,dp,dp_over_dp0,dp_over_analytic,window_mean_dp_over_dp0"]
        rows += [f"{t},0,0,{9.9 if t < end / 2 else dp},0" for t in (0.0, 0.005, 0.01, 0.015, 0.02)]
        (d / "pressure.csv").write_text("\n".join(rows) + "\n")
        head = ("step,time,particles_n,particles_mean_vx,coupling_momentum_defect,"
                "coupling_force_x,coupling_force_y,coupling_force_z")
        rows = [head] + [
            f"{k},{t},9000,{9.9 if t < end / 2 else (vx or 0) * U},"
            f"{defect[0] if k == 2 else 0},{defect[1] if k == 3 else 0},0,0"
            for k, t in enumerate((0.0, 0.005, 0.01, 0.015, 0.02))]
        (d / "series.csv").write_text("\n".join(rows) + "\n")


for m in st.INTERVALS:
    run_dir("settling", m, results={"settling_error": 0.00478 + 1e-5 * m})
run_dir("d1clean", 1, dp=1.0067)
run_dir("d1", 1, dp=1.0067 * 1.0024, vx=1.1113, defect=(2e-24, 1e-10))
run_dir("d1", 2, dp=1.0067 * 1.0014, vx=1.1113 * 0.99, defect=(3e-23, 1e-10), wall=50.0)
run_dir("d1", 3, status="watchdog")
run_dir("d1", 6, status="interrupted")

page = work / "coupling.md"
page.write_text("# page\n\ntext before\n\n<!-- BEGIN interval-study -->\nold\n"
                "<!-- END interval-study -->\n\ntext after\n")
rc = st.main(["--report-only", "--out-dir", str(work / "out"), "--doc", str(page)])
check(rc == 0, f"exit {rc}")
text = page.read_text()
check("old\n" not in text and "text before" in text and "text after" in text,
      "the block replaced between its markers, the rest kept")
rows = {ln.split("|")[1].strip(): [c.strip() for c in ln.split("|")[1:-1]]
        for ln in text.splitlines() if ln.startswith("| ") and ln[2].isdigit()}
check(sorted(rows, key=int) == [str(m) for m in st.INTERVALS], f"a row per interval: {sorted(rows)}")
r1, r2 = rows.get("1", []), rows.get("2", [])
check(len(r1) == 11 and len(r2) == 11, "11 columns")
if len(r2) == 11:
    check(r2[1] == "0.00480", f"settling error of interval 2: {r2[1]}")
    check(r2[3] == "1000", f"loop steps from run.json: {r2[3]}")
    check(r2[4] == "1.0014", f"D.1 Δp over the clean pipe (late half): {r2[4]}")
    check(r2[5] == "-0.100%", f"Δp/Δp0 against interval 1: {r2[5]}")
    check(r2[6] == "1.1002" and r2[7] == "-1.000%", f"⟨v_x⟩/U and against interval 1: {r2[6:8]}")
    check(r2[8] == "3e-13", f"largest defect over the largest force: {r2[8]}")
    check(r2[9] == "50" and r2[10] == "50%", f"wall and coupling share: {r2[9:11]}")
if len(r1) == 11:
    check(r1[5] == "+0.000%" and r1[7] == "+0.000%", "interval 1 against itself")
check("stopped by the watchdog" in " ".join(rows.get("3", [])), "interval 3 reads stopped")
check(rows.get("6", [""] * 5)[4] == "—", "an interrupted run is missing, not a number")
# the runs the tool would make: each case at each interval with the drag held, the clean pipe once
runs = st.runs_for(["settling", "d1"], [1, 2], 0.02, work / "o")
check(len(runs) == 5, f"2 × 2 runs and the clean pipe: {len(runs)}")
check(all(st.HELD in r[2] for r in runs), "every run holds the drag per loop step")
check(sum("d1clean" in str(r[1]) for r in runs) == 1, "the clean pipe once")

print(f"test_interval_study: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
