#!/usr/bin/python3
"""Restitution coefficient versus impact speed for the adhesive (JKR) head-on collision.

Runs `lbdem run inputs/dem_jkr_collision.toml` for a range of relative impact speeds V (in units
of the elastic sticking velocity V_s = 1.368 sqrt(F_c δ_c / m*), physics.md §4.3), reads the
measured restitution from each run.json and compares it with the energy balance
e = sqrt(1 - (V_s/V)²). Writes docs/restitution_curve.csv and docs/restitution_curve.png.

Usage: /usr/bin/python3 tools/restitution_curve.py [--lbdem build/dem/lbdem] [--deck ...]
       [--dt 1e-8] [--out docs]
"""
import argparse
import glob
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_case(lbdem, deck, ratio, vs, dt, work):
    v = 0.5 * ratio * vs  # each particle moves at V/2
    out = os.path.join(work, f"r{ratio:.4f}")
    # Slow impacts take longer to separate: end time scales like 1/V below 2 V_s.
    end = 3e-5 * max(1.0, 2.0 / ratio)
    cmd = [lbdem, "run", deck, "--quiet", "--out", out,
           "--set", f"particles.init.velocities=[{v:.17g},0.0,0.0,{-v:.17g},0.0,0.0]",
           "--set", f"particles.time_step.dt={dt:.17g}",
           "--set", f"simulation.end_time={end:.17g}"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "run.json")) as f:
        return json.load(f)["results"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    cands = sorted(glob.glob(os.path.join(ROOT, "build", "*", "lbdem")))
    ap.add_argument("--lbdem", default=os.environ.get("LBDEM", cands[0] if cands else "lbdem"))
    ap.add_argument("--deck", default=os.path.join(ROOT, "inputs", "dem_jkr_collision.toml"))
    ap.add_argument("--dt", type=float, default=1e-8, help="DEM step, s")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs"))
    a = ap.parse_args()
    vs = 3.19e-3  # first guess; replaced by the deck's own V_s from the first run
    ratios = np.concatenate([np.linspace(0.5, 0.98, 7), np.linspace(1.01, 1.2, 6),
                             np.linspace(1.3, 2.0, 5), [2.5, 3.0, 4.0, 6.0, 10.0]])
    rows = []
    with tempfile.TemporaryDirectory() as work:
        vs = run_case(a.lbdem, a.deck, 2.0, vs, a.dt, work)["sticking_velocity"]
        for r in ratios:
            res = run_case(a.lbdem, a.deck, r, vs, a.dt, work)
            assert abs(res["sticking_velocity"] - vs) < 1e-12, res["sticking_velocity"]
            V = res["impact_speed"]
            e = res["restitution"]
            ea = math.sqrt(1 - (vs / V) ** 2) if V > vs else 0.0
            rows.append((V, V / vs, e, ea, res["stuck"]))
            print(f"V/V_s={V / vs:7.4f} e={e:.5f} e_analytic={ea:.5f} stuck={int(res['stuck'])}")
    os.makedirs(a.out, exist_ok=True)
    csv = os.path.join(a.out, "restitution_curve.csv")
    with open(csv, "w") as f:
        f.write(f"# JKR head-on collision, no damping, dt={a.dt:g} s; V_s={vs:.6g} m/s "
                "(physics.md §4.3); e_analytic = sqrt(1-(V_s/V)^2)\n")
        f.write("impact_speed_m_s,V_over_Vs,restitution,restitution_analytic,stuck\n")
        for row in rows:
            f.write("{:.6g},{:.6g},{:.6g},{:.6g},{:d}\n".format(*row[:4], int(row[4])))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    x = np.array([r[1] for r in rows])
    fig, ax = plt.subplots(figsize=(6, 4))
    xs = np.linspace(1.0, x.max(), 400)
    ax.plot(xs, np.sqrt(1 - 1 / xs ** 2), "k-", label=r"$\sqrt{1-(V_s/V)^2}$")
    ax.plot([x.min(), 1.0], [0, 0], "k-")
    ax.plot(x, [r[2] for r in rows], "o", color="tab:red", label=f"lbdem, dt = {a.dt:g} s")
    ax.set_xscale("log")
    ax.set_xlabel(r"impact speed $V/V_s$")
    ax.set_ylabel("restitution coefficient e")
    ax.set_title("JKR head-on collision without damping (10 µm spheres)")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "restitution_curve.png"), dpi=120)
    print(f"wrote {csv} and restitution_curve.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
