#!/usr/bin/python3
"""Write the decks of the seed paper's Table 2 (inputs/paper/ and inputs/paper/quick/).

    /usr/bin/python3 tools/paper_decks.py [--check]

Every number comes from the paper's Tables 1-2 through the mapping of physics.md §1.3-1.6; the
assumptions are stated in each deck's header and in docs/paper-comparison.md:
- U is the mean inlet velocity (Table 1: 2.9167, 3.8889, 5.8333 mm/s); Re in Table 2 is a
  label (ρ_f 2R U/μ gives 0.972 × the label, ρ_f R U/μ as printed gives half of that);
- E* = λ ρ_p U² = 6.5 MPa for every row (the tables' "E = 1 GPa" disagrees with λ);
- γ = φ ρ_p U² R* with R* = r/2 (the paper's symbol list names the effective radius);
- 2D solid fraction = area fraction of circles, injected at the mean-flux rate φUH/(πd²/4);
- one-way cases: the analytic developed profile (the paper's assumption), the freeze wall,
  no tangential, rolling or twisting resistance (the paper's Eqs. 1-2 are "decoupled");
  two-way cases: the LBM fluid, adhesive JKR walls (no freeze), Mindlin sliding and
  Dominik-Tielens rolling (LIGGGHTS, the paper's §2.2), with the drag coefficient held for each
  fluid step (coupling.drag_update = "fluid_step": CFDEM holds its drag over a coupling
  interval, the paper's §2.2; docs/coupling.md "Drag update");
- the DEM step is lbdem's automatic step (≈ 8e-8 s at E* = 6.5 MPa; the paper's Table 1
  steps are ≈ 1e-7 s once read as dimensionless, physics.md §1.6 item 3).

Quick variants (inputs/paper/quick/) keep geometry, U, φ, γ and the solid fraction and change
only what sets the cost: E*/100 (the DEM step grows 5x), a shorter run (2D: t_2D = 15,
statistics from t_2D = 6; 3D: t_3D = 4, statistics from t_3D = 2, half a flow-through: the
pipe is still filling), and in 3D two-way a coarser fluid grid (dx = 20 µm).
--check: exit 1 when a committed deck differs from what this script writes (a test runs it).
"""
import argparse
import math
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "inputs" / "paper"

RHO_F, MU, RHO_P, D = 1000.0, 1.0e-3, 2600.0, 10.0e-6
R_STAR = D / 4
E_STAR = 6.5e6
H, L2D = 0.25e-3, 2.0e-3
R_CYL, L3D = 0.125e-3, 2.0e-3

# Table 2: case -> (U m/s, phi, lambda, t_2D, t_3D, two_way)
U = {"A": 2.9167e-3, "B": 3.8889e-3, "C": 5.8333e-3}
PHI = {1: 15.0, 2: 150.0, 3: 1500.0, 4: 15000.0}
T2D = {"A": 116.0, "B": 155.0, "C": 235.0}
T3D = 50.0


def cases():
    out = []
    for s in "ABC":
        for k in range(1, 5):
            out.append((f"{s}.{k}", "2d", U[s], PHI[k], T2D[s], False))
    for k in range(1, 5):
        out.append((f"A.{k}", "3d", U["A"], PHI[k], T3D, False))
    out.append(("D.1", "3d", U["A"], PHI[4], T3D, True))
    out.append(("D.2", "3d", U["C"], PHI[4], T3D, True))
    return out


def fmt(x):
    return f"{x:.6g}"


def deck(name, dim, u, phi, t_end_dimless, two_way, quick):
    W = H if dim == "2d" else 2 * R_CYL
    E = E_STAR / (100.0 if quick else 1.0)
    gamma = phi * RHO_P * u * u * R_STAR
    if quick:
        t_end_dimless = 15.0 if dim == "2d" else 4.0
    t_end = t_end_dimless * W / u
    # statistics after the filling (t_2D = 10, t_3D = 8: one flow-through); quick: once the
    # front has passed the planes' region (2D: x/H = 6 at t_2D = 4 on the centre line)
    t_start = ((6.0 if dim == "2d" else 2.0) if quick else (10.0 if dim == "2d" else 8.0)) * W / u
    lam = E / (RHO_P * u * u)
    tag = f"{name} ({dim.upper()}, {'two-way CFD-DEM' if two_way else 'one-way DEM'})"
    lines = [
        f"# {tag}: the seed paper's Table 2 case {name}"
        + (" — QUICK variant" if quick else "") + ".",
        f"# Re = {0.75 if u == U['A'] else (1.0 if u == U['B'] else 1.5)} (label), "
        f"phi = {fmt(phi)}, lambda = {fmt(lam)}"
        + (" (E*/100 of the paper's: quick)" if quick else "") + ", "
        + (f"t_2D = U t/H = {fmt(t_end_dimless)}" if dim == "2d"
           else f"t_3D = U t/(2R) = {fmt(t_end_dimless)}") + f" ({t_end:.4g} s).",
        "# Written by tools/paper_decks.py (do not edit by hand); assumptions: docs/paper-comparison.md.",
        "# Run: lbdem run THIS_DECK --threads 2; compare: tools/paper_report.py",
        "[simulation]",
        f"dimension = {2 if dim == '2d' else 3}",
        f"end_time = {fmt(t_end)}",
        f'paper_case = "{name}"',
        "seed = 1",
        "",
        "[geometry]",
    ]
    if dim == "2d":
        lines += ['shape = "channel"', f"length = {fmt(L2D)}", f"height = {fmt(H)}",
                  "cells_across = 50             # dx = 5 µm = d_p/2 (physics.md §1.4)"]
    else:
        coarse = quick and two_way
        lines += ['shape = "pipe"', f"length = {fmt(L3D)}", f"radius = {fmt(R_CYL)}",
                  ("cells_across = 13             # dx ≈ 20 µm (quick)" if coarse else
                   "cells_across = 25             # dx = 10 µm ≈ d_p (the paper's 84 000 cells)")]
    # τ, a numerical parameter (docs/coupling.md, "τ: error against cost", tools/tau_study.py):
    # at a fixed dx the density variation that carries Δp is δρ/ρ = Δp (τ − ½)² dx²/(3ρν²). The
    # two-way pipe at dx = 10 µm runs at the largest τ (in steps of 0.05) with δρ/ρ ≤ 0.9 %,
    # where D.1's Δp/Δp0 and mean particle velocity stayed within 0.1 % of τ = 0.65 (D.1: 0.8,
    # half the fluid steps; D.2, twice the velocity: 0.7). The coarse quick pipe (dx = 20 µm)
    # and the one-way decks (an analytic flow: τ sets only the clock) keep theirs.
    if dim == "2d":
        tau = "tau = 0.8"
    elif two_way and not coarse:
        dx = 2 * R_CYL / 25
        nu = MU / RHO_F
        dp = 8 * MU * u * L3D / R_CYL**2
        t = 0.5 + math.sqrt(0.009 * 3 * RHO_F * nu**2 / (dp * dx**2))
        t = math.floor(t * 20 + 1e-9) / 20
        tau = f'tau = {t:.2f}                    # δρ/ρ ≤ 0.9 %: docs/coupling.md, "τ: error against cost"'
    else:
        tau = "tau = 0.65"
    lines += ["", "[fluid]", f"density = {fmt(RHO_F)}", f"viscosity = {fmt(MU)}", tau]
    if dim == "3d":
        lines += ['walls = "interpolated"']
    lines += ['initial = "developed"', "", "[fluid.inlet]",
              f"velocity = {fmt(u)}          # m/s, mean inlet velocity U (Table 1)",
              'profile = "developed"', "", "[fluid.outlet]", "pressure = 0.0", "",
              "[particles]", f"diameter = {fmt(D)}", f"density = {fmt(RHO_P)}",
              f"effective_modulus = {fmt(E)}   # E* = lambda rho_p U^2",
              "poisson_ratio = 0.3",
              f"surface_energy = {gamma:.6g}   # gamma = phi rho_p U^2 R*, R* = r/2",
              "restitution = 0.5"]
    if not two_way:
        lines += ["", "[particles.contact]", 'tangential = "none"      # the paper\'s one-way DEM: no sliding,',
                  'rolling = "none"         # rolling or twisting resistance',
                  'twisting = "none"']
    else:
        lines += ["", "[particles.contact]", 'tangential = "mindlin"', 'rolling = "dominik_tielens"']
    lines += ["", "[particles.walls]", "adhesion = true",
              f"freeze = {'false' if two_way else 'true'}"
              + ("           # two-way: adhesive walls, resuspension possible" if two_way
                 else "            # the paper's freeze wall"),
              "", "[particles.init]", 'mode = "none"                 # the channel starts empty',
              "", "[particles.inject]",
              f"solid_fraction = {0.1 if dim == '2d' else 0.05}"
              + ("          # area fraction of circles (2D)" if dim == "2d" else "         # volume fraction"),
              'sampling = "flux"',
              "", "[coupling]", f'mode = "{"two_way" if two_way else "one_way"}"']
    if two_way:
        lines += ['drag = "beetstra"', 'kernel = "peskin4"',
                  f"filter_passes = {1 if quick else 4}",
                  'drag_update = "fluid_step"    # K_p held per fluid step, as CFDEM per coupling '
                  'interval']
    else:
        lines += ['fluid_field = "analytic"       # the paper\'s one-way assumption', 'drag = "stokes"']
    lines += ["", "[analysis]", f"start = {fmt(t_start)}             # after the initial filling",
              f"every = {fmt(W / u / 200)}"
              + "            # 200 analysis steps per unit of dimensionless time",
              "planes = [2.0, 4.0, 6.0]", "",
              "[output]", f"frames = {20 if quick else 100}",
              f"series_every = {fmt(W / u / 20)}",
              f"checkpoint_every = {fmt(t_end / 10)}"]
    return "\n".join(lines) + "\n"


def all_decks():
    out = {}
    for name, dim, u, phi, t, two in cases():
        stem = f"{dim}_{name.replace('.', '')}"
        out[OUT / f"{stem}.toml"] = deck(name, dim, u, phi, t, two, False)
        out[OUT / "quick" / f"{stem}.toml"] = deck(name, dim, u, phi, t, two, True)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="fail when a committed deck is stale")
    a = ap.parse_args()
    stale = []
    for path, text in all_decks().items():
        if a.check:
            if not path.exists() or path.read_text() != text:
                stale.append(path)
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    if a.check:
        if stale:
            print("stale paper decks (run tools/paper_decks.py):",
                  *[str(p.relative_to(ROOT)) for p in stale], sep="\n  ")
            return 1
        print(f"paper decks: {len(all_decks())} current")
        return 0
    print(f"wrote {len(all_decks())} decks under {OUT.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
