#!/usr/bin/python3
"""Head-on JKR impacts at the automatic DEM step against a 100x smaller step (issue 8 guard).

For every case — pair or wall, E* = 6.5 MPa or 1 GPa, adhesion number phi = 15 ... 15000
(gamma = phi rho_p U^2 R* with the paper's U = 5.8333 mm/s and R* = r/2, physics.md §1.6), no
damping or the Tsuji dashpot with e = 0.5, impact speed V = 1e-5 ... 1 m/s (half decades) plus
1.02, 1.05, 1.2 and 2 V_s (the elastic sticking speed, no damping only) — it runs

    lbdem run inputs/dem_jkr_impact.toml        (pair; automatic step)
    lbdem run inputs/dem_jkr_wall_impact.toml   (wall; automatic step)

and the same with particles.time_step.dt = automatic/100, and compares: stick or rebound, and
the restitution e = -v_n(after)/v_n(before). The gap at the start is phase·V·dt: the contact
begins inside the first step at that fraction of it, and the automatic step runs every case at
the phases 0.05, 0.37, 0.7 and 0.95 (the error depends on it; the reference at dt/100 runs at
0.37 and is converged at any). Writes docs/jkr_impacts.csv (a row per phase) and a
Markdown summary (docs/jkr_impacts.md): per family the largest |e - e_fine| and the outcome
mismatches, and the near-threshold rows.

Usage: /usr/bin/python3 tools/jkr_impacts.py [--lbdem build/release/lbdem] [--out docs]
       [--quick] [--set KEY=VALUE ...]
"""
import argparse
import csv
import glob
import json
import math
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RHO_P, D, U = 2600.0, 10e-6, 0.0058333
R_STAR = 0.25 * D  # pair R* = r/2 (the radius the paper's phi names, physics.md §1.6)


def gamma_of(phi):
    return phi * RHO_P * U * U * R_STAR


def lbdem_out(lbdem, args):
    return subprocess.run([lbdem] + args, check=True, capture_output=True, text=True).stdout


def check_value(text, name):
    m = re.search(r"^\s*" + re.escape(name) + r"\s+([-+0-9.eE]+)\s+\S+\s+\(([^)]*)\)", text, re.M)
    if not m:
        raise RuntimeError(f"'{name}' not in lbdem check output")
    return float(m.group(1)), m.group(2)


def case_sets(kind, E, phi, e, V):
    g = gamma_of(phi)
    sets = [f"particles.effective_modulus={E:.17g}", f"particles.surface_energy={g:.17g}",
            f"particles.restitution={e:.17g}"]
    return sets


def geometry_sets(kind, V, gap):
    r = 0.5 * D
    if kind == "pair":
        x0, x1 = 5e-5 - r - 0.5 * gap, 5e-5 + r + 0.5 * gap
        return [f"particles.init.positions=[{x0:.17g},5e-5,5e-5,{x1:.17g},5e-5,5e-5]",
                f"particles.init.velocities=[{0.5 * V:.17g},0,0,{-0.5 * V:.17g},0,0]"]
    return [f"particles.init.positions=[5e-5,{r + gap:.17g},5e-5]",
            f"particles.init.velocities=[0,{-V:.17g},0]"]


PHASES = (0.05, 0.37, 0.7, 0.95)


def run_case(lbdem, work, kind, E, phi, e, V, extra, phases=(0.37,)):
    deck = os.path.join(ROOT, "inputs",
                        "dem_jkr_impact.toml" if kind == "pair" else "dem_jkr_wall_impact.toml")
    base = case_sets(kind, E, phi, e, V) + extra
    chk = lbdem_out(lbdem, ["check", deck] + sum((["--set", s] for s in
                                                   base + geometry_sets(kind, V, 1e-9)), []))
    dt0, _ = check_value(chk, "DEM automatic step")
    _, tj = check_value(chk, "DEM step bound: JKR oscillation")
    _, th = check_value(chk, "DEM step bound: Hertz collision")
    T = max(float(tj.split("×")[1].split()[0]), float(th.split("×")[1].split()[0]))
    res = {}
    runs = [(("auto", ph), [], ph) for ph in phases]
    runs.append((("fine", 0.37), [f"particles.time_step.dt={dt0 / 100:.17g}"], 0.37))
    for label, dt_sets, phase in runs:
        gap = phase * V * dt0
        # Long enough to see a stick (40 periods), short enough that a rebound never reaches
        # the box walls (20 µm of travel after a contact of a few periods).
        end = gap / V + min(40.0 * T, 3.0 * T + 1e-5 / V)
        out = os.path.join(work, label[0])
        args = ["run", deck, "--quiet", "--out", out, "--set", f"simulation.end_time={end:.17g}"]
        for s in base + geometry_sets(kind, V, gap) + dt_sets:
            args += ["--set", s]
        lbdem_out(lbdem, args)
        with open(os.path.join(out, "run.json")) as f:
            j = json.load(f)
        r = j["results"]
        res[label] = dict(e=r["restitution"], stuck=int(r["stuck"]), Vs=r["sticking_velocity"],
                          steps=int(r["steps_per_contact"]), wall=j["timings"]["wall_s"],
                          dt=j["derived"]["DEM step"]["value"])
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    cands = sorted(glob.glob(os.path.join(ROOT, "build", "*", "lbdem")))
    ap.add_argument("--lbdem", default=os.environ.get("LBDEM", cands[0] if cands else "lbdem"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    ap.add_argument("--quick", action="store_true", help="decades only, phi 15 and 15000")
    ap.add_argument("--set", action="append", default=[], help="extra KEY=VALUE for every run")
    a = ap.parse_args()
    speeds = [10 ** (k / 2) for k in range(-10, 1)]
    phis = [15, 150, 1500, 15000]
    if a.quick:
        speeds, phis = [10.0 ** k for k in range(-5, 1)], [15, 15000]
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for kind in ("pair", "wall"):
            for E in (6.5e6, 1e9):
                for phi in phis:
                    for e in (1.0, 0.5):
                        Vs = None
                        vs = list(speeds)
                        if e == 1.0:
                            probe = run_case(a.lbdem, work, kind, E, phi, e, 1.0, a.set)
                            Vs = probe[("auto", 0.37)]["Vs"]
                            vs += [f * Vs for f in (1.02, 1.05, 1.2, 2.0)]
                        for V in sorted(vs):
                            r = run_case(a.lbdem, work, kind, E, phi, e, V, a.set, PHASES)
                            rf = r[("fine", 0.37)]
                            for ph in PHASES:
                                ra = r[("auto", ph)]
                                row = dict(kind=kind, E=E, phi=phi, e_in=e, V=V, phase=ph,
                                           V_over_Vs=V / ra["Vs"], stuck_auto=ra["stuck"],
                                           stuck_fine=rf["stuck"], e_auto=ra["e"],
                                           e_fine=rf["e"], de=abs(ra["e"] - rf["e"]),
                                           steps_auto=ra["steps"], dt_auto=ra["dt"])
                                rows.append(row)
                                print("{kind} E={E:.3g} phi={phi} e={e_in} V={V:.3e} "
                                      "V/Vs={V_over_Vs:.3f} phase={phase} stuck "
                                      "{stuck_auto}/{stuck_fine} e {e_auto:.5f}/{e_fine:.5f}"
                                      " |de|={de:.2e} steps={steps_auto}".format(**row),
                                      flush=True)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "jkr_impacts.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    fam = {}
    for r in rows:
        k = (r["kind"], r["E"], r["phi"], r["e_in"])
        d = fam.setdefault(k, dict(n=0, mismatch=0, de=0.0, where=""))
        d["n"] += 1
        d["mismatch"] += r["stuck_auto"] != r["stuck_fine"]
        if r["de"] > d["de"]:
            d["de"], d["where"] = r["de"], f"{r['V_over_Vs']:.3g} | {r['phase']}"
    cmd = " ".join(["tools/jkr_impacts.py"] + (["--quick"] if a.quick else []) +
                   [f"--set {x}" for x in a.set])
    lines = ["# Head-on JKR impacts: the automatic step against dt/100",
             "",
             f"*Written by `{cmd}`; do not edit by hand. Method and discussion: "
             "[dem.md](dem.md), \"Contact events\".*",
             "",
             "Per family, the cases (speeds 1e-5–1 m/s in half decades, and without damping "
             "1.02, 1.05, 1.2 and 2 V_s; each at the touch phases 0.05, 0.37, 0.7 and 0.95 of a "
             "step), how many stick at one step and rebound at the other, "
             "and the largest difference of the restitution e = −v_n(after)/v_n(before). "
             "Rows: docs/jkr_impacts.csv.",
             "",
             "| contact | E* (Pa) | φ | e (Tsuji) | cases | outcome differs | max \\|e − e_fine\\| | at V/V_s | phase |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (kind, E, phi, e), d in fam.items():
        lines.append(f"| {kind} | {E:.3g} | {phi} | {'none' if e == 1 else e} | {d['n']} | "
                     f"{d['mismatch']} | {d['de']:.4f} | {d['where']} |")
    worst = max(r["de"] for r in rows)
    lines.append("")
    lines.append(f"Largest |e − e_fine| over all {len(rows)} cases: {worst:.4f}; outcome "
                 f"mismatches: {sum(r['stuck_auto'] != r['stuck_fine'] for r in rows)}.")
    with open(os.path.join(a.out, "jkr_impacts.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    sys.exit(main())
