#!/usr/bin/python3
"""CTest test_tau_study: tools/tau_study.py --report-only on a synthetic run tree (run.json,
pressure.csv and series.csv with the headers lbdem writes) whose values are known: every row of
the table is written, the D.1 ratios are taken against the clean pipe at the same τ and against
τ = 0.65, the second-half means are used (not the last row), a run the watchdog stopped reads
as stopped, an unfinished one as missing, and the block lands between its markers in the page.

usage: test_tau_study.py TOOLS_DIR WORK_DIR"""
import json
import shutil
import sys
from pathlib import Path

sys.dont_write_bytecode = True
tools, work = Path(sys.argv[1]).resolve(), Path(sys.argv[2])
sys.path.insert(0, str(tools))
import tau_study as ts  # noqa: E402

shutil.rmtree(work, ignore_errors=True)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def run_dir(case, tau, status="completed", results=None, dp=None, vx=None, end=0.02):
    d = work / "out" / case / f"tau{tau:g}"
    d.mkdir(parents=True)
    dt = (tau - 0.5) * 1e-10 / 3e-6
    (d / "run.json").write_text(json.dumps({
        "status": status, "message": "fluid unstable at step 100" if status == "watchdog" else "",
        "resolved": {"simulation.end_time": end},
        "derived": {"density variation": {"value": 0.1 * (tau - 0.5) ** 2}},
        "results": results or {}, "timings": {"steps": round(end / dt), "wall_s": 10.0, "dt": dt}}))
    if dp is not None:  # early half 9.9 (must be ignored), late half the value
        rows = ["time,dp,dp_over_dp0,dp_over_analytic,window_mean_dp_over_dp0"]
        rows += [f"{t},0,0,{9.9 if t < end / 2 else dp},0" for t in (0.0, 0.005, 0.01, 0.015, 0.02)]
        (d / "pressure.csv").write_text("\n".join(rows) + "\n")
        head = "step,time,particles_n,particles_mean_vx"
        rows = [head] + [f"{k},{t},9000,{9.9 if t < end / 2 else vx * ts.U if vx else 0}"
                         for k, t in enumerate((0.0, 0.005, 0.01, 0.015, 0.02))]
        (d / "series.csv").write_text("\n".join(rows) + "\n")


for t in ts.TAUS:
    run_dir("pipe", t, results={"l2_error": 0.001 * t, "flux_error": 0.002 * t})
    run_dir("settling", t, results={"settling_error": 0.00478})
run_dir("d1clean", 0.65, dp=1.0027)
run_dir("d1", 0.65, dp=1.0027 * 1.0026, vx=1.1103)
run_dir("d1clean", 0.8, dp=1.0067)
run_dir("d1", 0.8, dp=1.0067 * 1.0024, vx=1.1113)
run_dir("d1clean", 1.5, status="watchdog")
run_dir("d1", 1.5, status="watchdog")
run_dir("d1clean", 1.0, status="interrupted")

page = work / "coupling.md"
page.write_text("# page\n\ntext before\n\n<!-- BEGIN tau-study -->\nold\n<!-- END tau-study -->\n"
                "\ntext after\n")
rc = ts.main(["--report-only", "--out-dir", str(work / "out"), "--doc", str(page)])
check(rc == 0, f"exit {rc}")
text = page.read_text()
check("old\n" not in text and "text before" in text and "text after" in text,
      "the block replaced between its markers, the rest kept")
rows = {ln.split("|")[1].strip(): [c.strip() for c in ln.split("|")[1:-1]]
        for ln in text.splitlines() if ln.startswith("| ") and ln[2].isdigit()}
check(sorted(rows, key=float) == [f"{t:g}" for t in ts.TAUS], f"a row per τ: {sorted(rows)}")
r65, r8 = rows.get("0.65", []), rows.get("0.8", [])
check(len(r65) == 15 and len(r8) == 15, "15 columns")
if len(r8) == 15:
    check(r8[3] == "0.0008" and r8[4] == "0.0016", f"pipe errors of τ = 0.8: {r8[3:5]}")
    check(r8[8] == "1.0067", f"clean Δp/Δp_analytic from the late half: {r8[8]}")
    check(r8[9] == "1.0024", f"D.1 Δp over the clean pipe at the same τ: {r8[9]}")
    check(r8[10] == "-0.02%", f"Δp/Δp0 against τ = 0.65: {r8[10]}")
    check(r8[11] == "0.24%", f"the particles' share: {r8[11]}")
    check(r8[12] == "1.1113" and r8[13] == "+0.09%", f"⟨v_x⟩/U and against 0.65: {r8[12:14]}")
    check(r8[7] == "0.90%", f"δρ/ρ from run.json: {r8[7]}")
if len(r65) == 15:
    check(r65[10] == "+0.00%" and r65[13] == "+0.00%", "τ = 0.65 against itself")
check("stopped by the watchdog" in " ".join(rows.get("1.5", [])), "τ = 1.5 reads stopped")
check(rows.get("1", [""] * 9)[8] == "—", "an interrupted run is missing, not a number")

print(f"test_tau_study: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
