#!/usr/bin/python3
"""The coupling interval over a live fluid as a numerical parameter (issue 17 item 2): the
observables of the two-way cases against coupling.interval, each beside its cost, and the table
of docs/coupling.md ("Coupling interval: error against cost").

    /usr/bin/python3 tools/interval_study.py [--lbdem build/release/lbdem] [--intervals 1,2,3,...]
        [--cases settling,d1] [--window 0.02] [--threads 1] [--jobs 1] [--reuse]
        [--report-only] [--out-dir out/interval] [--doc docs/coupling.md]

Every run holds the drag per loop step (coupling.drag_update = "fluid_step", which an interval
needs), so interval 1 is the reference of its column. The cases are tau_study's (the same decks
and windows, at the decks' own τ):

- settling: inputs/settling_3d.toml, one sphere (d = Δx) settling two-way with the self-induced
  velocity correction, against Hasimoto's periodic array: the settling velocity's error, and its
  change against interval 1;
- d1: inputs/paper/3d_D1.toml over a short window from a random fill at φ = 0.05: Δp/Δp0 (Δp0
  the clean pipe's, tau_study's d1clean at interval 1) and the particles' mean axial velocity
  over U, both against interval 1, and the largest momentum defect of an exchange
  (coupling_momentum_defect) against the particles' force.

Cost: loop steps, wall seconds and the coupling's share (run.json; one thread per run, `--jobs`
runs side by side: compare wall times within one table only). Runs go to out/interval/<case>/m<M>/."""
import argparse
import concurrent.futures as cf
import json
import math
import sys
from pathlib import Path

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
from paper_report import run_case  # noqa: E402  (kept, continued or run from the start)
from performance_report import replace_block  # noqa: E402  (a generated block of a page)
from tau_study import case_runs, fmt, measure, read_rows  # noqa: E402  (the same cases)

INTERVALS = [1, 2, 3, 4, 6, 8, 12]
HELD = "coupling.drag_update=fluid_step"


def runs_for(cases, intervals, window, out):
    """(deck, folder, --set list) of every run: each case at each interval, and the clean pipe
    (no particles: the interval changes nothing there) once."""
    defs = case_runs(window)
    runs = []
    for c in cases:
        deck, sets = defs[c]
        for m in sorted(intervals, reverse=True):  # the long intervals (cheap) first
            runs.append((deck, out / c / f"m{m}", sets + [HELD, f"coupling.interval={m}"]))
    if "d1" in cases:
        deck, sets = defs["d1clean"]
        runs.append((deck, out / "d1clean" / "m1", sets + [HELD, "coupling.interval=1"]))
    return runs


def measure_interval(case, folder):
    """tau_study's observables, and the coupling's share and the momentum defect."""
    m = measure(case, folder)
    if not m or m.get("stopped"):
        return m
    j = json.loads((folder / "run.json").read_text())
    res = j.get("results", {})
    wall = m.get("wall_s", math.nan)
    m["coupling_share"] = res.get("coupling_wall_s", math.nan) / wall if wall else math.nan
    rows = read_rows(folder / "series.csv")
    if rows and "coupling_momentum_defect" in rows[0]:
        m["defect"] = max(float(r["coupling_momentum_defect"]) for r in rows)
        m["force"] = max(math.hypot(float(r["coupling_force_x"]), float(r["coupling_force_y"]),
                                    float(r["coupling_force_z"])) for r in rows)
    m["loop_steps"] = j.get("timings", {}).get("steps", math.nan)
    return m


def table(res, intervals, window):
    """The markdown block for docs/coupling.md."""
    s_ref = (res.get("settling", {}).get(1) or {}).get("settling_error")
    d_ref = res.get("d1", {}).get(1) or {}
    clean = (res.get("d1clean", {}).get(1) or {}).get("dp_ratio", math.nan)

    def rel(a, b):
        return a / b - 1 if a is not None and b and not math.isnan(a) and not math.isnan(b) \
            else math.nan

    lines = [
        "`/usr/bin/python3 tools/interval_study.py` (the drag held per loop step in every run; "
        "one thread per run; the wall seconds are this machine's and comparable within a column "
        f"only; D.1 over its first {window:g} s from a random fill at φ = 0.05, at τ = 0.8):\n",
        "| coupling.interval | settling error | settling wall s | D.1 loop steps "
        "| D.1 Δp/Δp0 | vs interval 1 | D.1 ⟨v_x⟩/U | vs interval 1 "
        "| D.1 largest momentum defect / force | D.1 wall s | D.1 coupling share |",
        "|" + "---|" * 11]
    for m in intervals:
        s = res.get("settling", {}).get(m) or {}
        d = res.get("d1", {}).get(m) or {}
        if d.get("stopped") or s.get("stopped"):
            lines.append(f"| {m} | stopped by the watchdog |" + " |" * 9)
            continue
        dp = d.get("dp_ratio", math.nan) / clean if clean == clean else math.nan
        dp_ref = d_ref.get("dp_ratio", math.nan) / clean if clean == clean else math.nan
        defect = d.get("defect", math.nan) / d.get("force", math.nan) if d.get("force") \
            else math.nan
        lines.append(
            f"| {m} | {fmt(s.get('settling_error'), '.5f')} | {fmt(s.get('wall_s'), '.1f')} "
            f"| {fmt(d.get('loop_steps'), '.0f')} | {fmt(dp, '.4f')} | {fmt(rel(dp, dp_ref), '+.3%')} "
            f"| {fmt(d.get('vx_over_u'), '.4f')} "
            f"| {fmt(rel(d.get('vx_over_u'), d_ref.get('vx_over_u')), '+.3%')} "
            f"| {fmt(defect, '.2g')} | {fmt(d.get('wall_s'), '.0f')} "
            f"| {fmt(d.get('coupling_share'), '.0%')} |")
    if s_ref is None:
        lines.append("\n(no settling run at interval 1: no reference)")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lbdem", default=str(ROOT / "build/release/lbdem"))
    ap.add_argument("--intervals", default=",".join(str(m) for m in INTERVALS))
    ap.add_argument("--cases", default="settling,d1")
    ap.add_argument("--window", type=float, default=0.02, help="D.1 window (s)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--out-dir", default=str(ROOT / "out/interval"))
    ap.add_argument("--doc", default=str(ROOT / "docs/coupling.md"))
    a = ap.parse_args(argv)
    intervals = [int(x) for x in a.intervals.split(",")]
    cases = a.cases.split(",")
    out = Path(a.out_dir)
    if not a.report_only:
        runs = runs_for(cases, intervals, a.window, out)
        with cf.ThreadPoolExecutor(max(1, a.jobs)) as ex:
            list(ex.map(lambda r: run_case(a.lbdem, ROOT / r[0], r[1], r[2], a.threads, a.reuse),
                        runs))
    res = {c: {m: measure_interval(c, out / c / f"m{m}") for m in intervals}
           for c in cases}
    res["d1clean"] = {1: measure("d1clean", out / "d1clean" / "m1")}
    body = table(res, intervals, a.window)
    print(body)
    doc = Path(a.doc)
    doc.write_text(replace_block(doc.read_text(), "interval-study", body))
    return 0


if __name__ == "__main__":
    sys.exit(main())
