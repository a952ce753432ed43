#!/usr/bin/python3
"""Issue 16's deck-level guard of the implicit aggregates and the coupling interval: a paper
deck (default the quick 2D A.4 at the paper's stiffness, E* = 6.5 MPa) run for N seeds with the
defaults (free flights, islands, coupling.interval = auto) and with the previous default (free
flights only: no islands, one drag refresh per fluid step; its flights are exact to 1e-8 d
against the plain single-rate step, tests/validation/dem/test_multirate.cpp). For each
observable the two sets of seeds are compared by Welch's two-sample t (each sample's standard
deviation floored at one count, the observables being counts); |t| <= 2.31 (two-sided 95 %,
8 degrees of freedom for 5 + 5 seeds) is "within the scatter".

Observables: aggregates crossing the last analysis plane per size class (1, 2-6, 7-18, >= 19,
as the paper reads its Figs. 6, 11, 13), number- and particle-weighted; wall-attached particles
at the end (aggregates.csv); the mean N_tot over the analysis window (run.json).

    /usr/bin/python3 tools/island_guard.py [--seeds 5] [--jobs 2] [--deck D] [--set K=V ...]

Writes out/island_guard/summary.json and prints a Markdown table with the wall times.
"""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import pathlib
import subprocess
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import seed_stats as ss  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
MODES = {
    "defaults": [],
    "previous": ["particles.time_step.implicit_aggregates=false", 'coupling.interval="1"'],
}
CLASSES = [(lo, hi) for lo, hi, _ in ss.SIZE_CLASSES]
T_CRIT = 2.31


def run_one(lbdem, deck, sets, mode, seed, out):
    d = out / f"{mode}_{seed}"
    cmd = [str(lbdem), "run", str(deck), "--threads", "1", "--out", str(d), "--quiet",
           "--set", f"simulation.seed={seed}", "--set", "output.vtk=false"]
    for s in sets + MODES[mode]:
        cmd += ["--set", s]
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.monotonic() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {p.returncode}\n{p.stderr}")
    return mode, seed, d, wall


def observables(d):
    rows = list(csv.DictReader(open(d / "crossings.csv")))
    last = max(int(r["plane"]) for r in rows)
    obs = {}
    for lo, hi in CLASSES:
        name = f"{lo}" if lo == hi else (f">={lo}" if math.isinf(hi) else f"{lo}-{hi}")
        n = p = 0
        for r in rows:
            if int(r["plane"]) != last:
                continue
            size = int(r["size"])
            if lo <= size <= hi or (math.isinf(hi) and int(r["size_open"]) == 1):
                n += int(r["count"])
                p += int(r["particles"])
        obs[f"crossing aggregates {name}"] = n
        obs[f"crossing particles {name}"] = p
    agg = list(csv.DictReader(open(d / "aggregates.csv")))
    obs["wall-attached particles (end)"] = int(float(agg[-1]["wall_particles"]))
    res = json.load(open(d / "run.json"))["results"]
    if res.get("analysis_n_tot_mean") is not None:  # null before the averaging window
        obs["mean N_tot"] = float(res["analysis_n_tot_mean"])
    obs["N_tot (end)"] = float(res["analysis_n_tot"])
    return obs


def welch(a, b):
    """Welch's |t| with each sample's standard deviation floored at one count."""
    return ss.welch_t(a, b, floor=1.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--deck", default=str(ROOT / "inputs/paper/quick/2d_A4.toml"))
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--set", action="append", default=None,
                    help="extra deck override (default: particles.effective_modulus=6.5e6)")
    ap.add_argument("--lbdem", default=str(ROOT / "build/release/lbdem"))
    ap.add_argument("--out", default=str(ROOT / "out/island_guard"))
    a = ap.parse_args()
    sets = a.set if a.set is not None else ["particles.effective_modulus=6.5e6"]
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(m, s) for s in range(1, a.seeds + 1) for m in ("previous", "defaults")]
    res = {}
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        futs = [ex.submit(run_one, a.lbdem, a.deck, sets, m, s, out) for m, s in jobs]
        for f in cf.as_completed(futs):
            mode, seed, d, wall = f.result()
            res[(mode, seed)] = (observables(d), wall)
            print(f"{mode} seed {seed}: {wall:.1f} s", file=sys.stderr)
    names = [n for n in res[("defaults", 1)][0] if all(n in o for o, _ in res.values())]
    table = []
    worst = 0.0
    for n in names:
        prev = [res[("previous", s)][0][n] for s in range(1, a.seeds + 1)]
        new = [res[("defaults", s)][0][n] for s in range(1, a.seeds + 1)]
        mp, mn, t = welch(prev, new)
        worst = max(worst, t)
        table.append({"observable": n, "previous": prev, "defaults": new, "mean_previous": mp,
                      "mean_defaults": mn, "welch_t": t})
    walls = {m: [res[(m, s)][1] for s in range(1, a.seeds + 1)] for m in MODES}
    summary = {"deck": a.deck, "sets": sets, "seeds": a.seeds, "t_crit": T_CRIT,
               "worst_t": worst, "holds": worst <= T_CRIT, "rows": table, "wall_s": walls}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(f"`tools/island_guard.py` on {pathlib.Path(a.deck).name} with {' '.join(sets)}, "
          f"{a.seeds} seeds each:\n")
    print("| observable | previous default (per seed) | defaults (per seed) | means | Welch t |")
    print("|---|---|---|---|---|")
    for r in table:
        fmt = (lambda v: f"{v:.0f}") if all(float(x).is_integer() for x in r["previous"] +
                                            r["defaults"]) else (lambda v: f"{v:.1f}")
        print(f"| {r['observable']} | {' '.join(fmt(v) for v in r['previous'])} | "
              f"{' '.join(fmt(v) for v in r['defaults'])} | {r['mean_previous']:.1f} / "
              f"{r['mean_defaults']:.1f} | {r['welch_t']:.2f} |")
    med = {m: sorted(w)[len(w) // 2] for m, w in walls.items()}
    print(f"\nwall time per run, median of {a.seeds} (1 thread, {a.jobs} runs side by side): "
          f"previous {med['previous']:.0f} s, defaults {med['defaults']:.0f} s; worst |t| "
          f"{worst:.2f} ({'within' if worst <= T_CRIT else 'NOT within'} the scatter, "
          f"t_crit {T_CRIT})")
    return 0 if worst <= T_CRIT else 1


if __name__ == "__main__":
    sys.exit(main())
