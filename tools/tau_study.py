#!/usr/bin/python3
"""The relaxation time τ as a numerical parameter (issue 17 item 3): the paper's observables
against τ with TRT (Λ = 3/16) at the 3D two-way case's resolution (Δx = 10 µm), each beside its
cost, and the table of docs/coupling.md ("τ: error against cost").

    /usr/bin/python3 tools/tau_study.py [--lbdem build/release/lbdem] [--taus 0.55,0.65,...]
        [--cases pipe,settling,d1] [--window 0.02] [--threads 1] [--jobs 1] [--reuse]
        [--report-only] [--out-dir out/tau] [--doc docs/coupling.md]

At a fixed Δx and viscosity the fluid step is Δt = (τ − ½)Δx²/(3ν): τ = 1 takes 3.3× fewer
steps than the paper deck's 0.65, τ = 1.5 6.7× fewer. The cases:

- pipe: the steady Hagen–Poiseuille flow of inputs/pipe_3d.toml at D.1's resolution (25 nodes
  across, R = 125 µm) and D.1's mean velocity U = 2.9167 mm/s (body force 8μU/R²); the L2 error
  of the profile and the flux error, which at a fixed flux is the error of the steady Δp;
- settling: inputs/settling_3d.toml (one sphere, d = Δx, two-way, Hasimoto's periodic array):
  the settling velocity's error;
- d1clean: the same pipe without particles (inlet, outlet, Bouzidi wall): Δp over the analytic
  8μUL/R², and the density variation δρ/ρ that carries Δp (∝ (τ − ½)², lbdem check's warning
  above 1 %);
- d1: inputs/paper/3d_D1.toml over a short window from a random fill at the injection's solid
  fraction (0.05, the fluid's velocity given to the particles at the start, the injection on):
  Δp/Δp0 (Δp0 the clean pipe's at the same τ; both the analysis' dp_over_analytic averaged over
  the window's second half) and the particles' mean axial velocity over U (the same average),
  each against the paper deck's τ = 0.65; beside it the particles' share of Δp, Δp/Δp0 − 1.

Cost: the run's fluid steps and wall seconds (run.json; one thread per run, `--jobs` runs side by
side: compare wall times within one table only). The runs go to out/tau/<case>/tau<τ>/."""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import sys
from pathlib import Path

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
from paper_report import run_case  # noqa: E402  (kept, continued or run from the start)
from performance_report import replace_block  # noqa: E402  (a generated block of a page)
TAUS = [0.55, 0.65, 0.8, 1.0, 1.2, 1.5]
PAPER_TAU = 0.65

MU, U, R = 1e-3, 2.9167e-3, 1.25e-4
G_PIPE = 8 * MU * U / R**2  # N/m³: the body force that drives Hagen–Poiseuille at mean U


def case_runs(window):
    """(case, deck, --set list) for each case; τ is added per run."""
    return {
        "pipe": ("inputs/pipe_3d.toml",
                 ["geometry.cells_across=25", "geometry.length=6e-05",
                  f"fluid.body_force=[{G_PIPE:.6g}, 0.0, 0.0]", "output.frames=0"]),
        "settling": ("inputs/settling_3d.toml", ["output.frames=0"]),
        "d1clean": ("inputs/paper/3d_D1.toml",
                    [f"simulation.end_time={window}", "particles.inject.solid_fraction=1e-9",
                     "analysis.start=0", "output.frames=0", "output.checkpoint_at_end=false",
                     f"output.series_every={window / 20:.6g}"]),
        "d1": ("inputs/paper/3d_D1.toml",
               [f"simulation.end_time={window}", "particles.init.mode=random",
                "particles.init.solid_fraction=0.05", "coupling.initial_velocity=fluid",
                "analysis.start=0", "output.frames=0", "output.checkpoint_at_end=false",
                f"output.series_every={window / 20:.6g}"]),
    }


def read_rows(path):
    if not path.exists():
        return []
    with open(path) as f:
        return list(csv.DictReader(r for r in f if not r.startswith("#")))


def measure(case, out):
    """The case's observables and cost from a finished run folder; None if it did not finish."""
    rj = out / "run.json"
    if not rj.exists():
        return None
    j = json.loads(rj.read_text())
    if j.get("status") != "completed":
        # a run the watchdog stopped (the density bound) is a result too: that τ is out
        return {"stopped": True} if j.get("status") == "watchdog" else None
    res, tim = j.get("results", {}), j.get("timings", {})
    m = {"steps": tim.get("steps", math.nan), "wall_s": tim.get("wall_s", math.nan),
         "dt": tim.get("dt", math.nan)}
    if case == "pipe":
        m["l2_error"] = res.get("l2_error", math.nan)
        m["flux_error"] = res.get("flux_error", math.nan)
    elif case == "settling":
        m["settling_error"] = res.get("settling_error", math.nan)
    else:
        dv = j.get("derived", {}).get("density variation", {}).get("value", math.nan)
        m["density_variation"] = dv
        # means over the window's second half (Δp fluctuates by ±0.2 % from step to step as
        # particles cross the measuring planes)
        t_end = float(j.get("resolved", {}).get("simulation.end_time", math.nan))

        def late_mean(rows, col, scale=1.0):
            v = [float(r[col]) * scale for r in rows if float(r["time"]) >= 0.5 * t_end]
            return sum(v) / len(v) if v else math.nan

        m["dp_ratio"] = late_mean(read_rows(out / "pressure.csv"), "dp_over_analytic")
        se = read_rows(out / "series.csv")
        if "particles_mean_vx" in (se[0] if se else {}):
            m["vx_over_u"] = late_mean(se, "particles_mean_vx", 1 / U)
            m["particles"] = float(se[-1]["particles_n"])
    return m


def fmt(v, spec=".3g"):
    return "—" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def table(results, taus, window):
    """The markdown block for docs/coupling.md."""
    lines = []

    def loaded(t):
        """D.1's Δp over the clean pipe's at the same τ, and ⟨v_x⟩/U."""
        d = results.get("d1", {}).get(t)
        c = results.get("d1clean", {}).get(t)
        if not d or not c or d.get("stopped") or c.get("stopped"):
            return math.nan, math.nan
        return d["dp_ratio"] / c["dp_ratio"], d["vx_over_u"]

    ref_dp, ref_v = loaded(PAPER_TAU)
    lines.append(
        "`/usr/bin/python3 tools/tau_study.py` (TRT, Λ = 3/16, Δx = 10 µm; one thread per run; "
        "the wall seconds are this machine's and comparable within a column only; D.1 over "
        f"its first {window:g} s from a random fill at φ = 0.05):\n")
    lines.append("| τ | Δt (s) | fluid steps per simulated s | pipe L2 error | pipe flux error "
                 "| settling error | settling wall s | D.1 δρ/ρ of Δp | D.1 clean Δp/Δp_analytic "
                 "| D.1 Δp/Δp0 | vs τ = 0.65 | the particles' share Δp/Δp0 − 1 | D.1 ⟨v_x⟩/U "
                 "| vs τ = 0.65 | D.1 wall s |")
    lines.append("|" + "---|" * 15)
    for t in taus:
        p = results.get("pipe", {}).get(t) or {}
        s = results.get("settling", {}).get(t) or {}
        c = results.get("d1clean", {}).get(t) or {}
        d = results.get("d1", {}).get(t) or {}
        dt = next((x["dt"] for x in (p, s, c, d) if x and not math.isnan(x.get("dt", math.nan))),
                  math.nan)
        dp, v = loaded(t)
        if c.get("stopped") or d.get("stopped"):
            stop = "stopped by the watchdog (δρ/ρ > 10 %)"
            lines.append(f"| {t:g} | {fmt(dt)} | {fmt(1 / dt if dt == dt else math.nan, '.0f')} "
                         f"| {fmt(p.get('l2_error'))} | {fmt(p.get('flux_error'))} "
                         f"| {fmt(s.get('settling_error'))} | {fmt(s.get('wall_s'), '.1f')} "
                         f"| {stop} |" + " |" * 7)
            continue
        rel_dp = dp / ref_dp - 1 if ref_dp == ref_dp else math.nan
        rel_v = v / ref_v - 1 if ref_v == ref_v else math.nan
        lines.append(
            f"| {t:g} | {fmt(dt)} | {fmt(1 / dt if dt == dt else math.nan, '.0f')} "
            f"| {fmt(p.get('l2_error'))} | {fmt(p.get('flux_error'))} "
            f"| {fmt(s.get('settling_error'))} | {fmt(s.get('wall_s'), '.1f')} "
            f"| {fmt(c.get('density_variation'), '.2%')} | {fmt(c.get('dp_ratio'), '.4f')} "
            f"| {fmt(dp, '.4f')} | {fmt(rel_dp, '+.2%')} | {fmt(dp - 1, '.2%')} "
            f"| {fmt(v, '.4f')} | {fmt(rel_v, '+.2%')} | {fmt(d.get('wall_s'), '.0f')} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lbdem", default=str(ROOT / "build/release/lbdem"))
    ap.add_argument("--taus", default=",".join(f"{t:g}" for t in TAUS))
    ap.add_argument("--cases", default="pipe,settling,d1clean,d1")
    ap.add_argument("--window", type=float, default=0.02, help="D.1 window (s)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--out-dir", default=str(ROOT / "out/tau"))
    ap.add_argument("--doc", default=str(ROOT / "docs/coupling.md"))
    a = ap.parse_args(argv)
    taus = [float(x) for x in a.taus.split(",")]
    cases = a.cases.split(",")
    out = Path(a.out_dir)
    defs = case_runs(a.window)
    runs = [(defs[c][0], out / c / f"tau{t:g}", defs[c][1] + [f"fluid.tau={t:g}"])
            for c in cases for t in sorted(taus)]  # the small τ (many steps) first
    if not a.report_only:
        with cf.ThreadPoolExecutor(max(1, a.jobs)) as ex:
            list(ex.map(lambda r: run_case(a.lbdem, ROOT / r[0], r[1], r[2], a.threads, a.reuse),
                        runs))
    results = {c: {t: measure(c, out / c / f"tau{t:g}") for t in taus} for c in defs}
    body = table(results, taus, a.window)
    print(body)
    doc = Path(a.doc)
    doc.write_text(replace_block(doc.read_text(), "tau-study", body))
    return 0


if __name__ == "__main__":
    sys.exit(main())
