#!/usr/bin/python3
"""Regenerate docs/validation.md: the validation suite's errors with their run times, and
error-versus-run-time series through tools/convergence.py.

    /usr/bin/python3 tools/validation_report.py [--lbdem build/release/lbdem] [--skip-ctest]
        [--skip-series] [--only NAME ...]

It runs `ctest -L validation -V` in build/release, collects every line
`VALIDATION case=<name> error=<e> wall_s=<t> [k=v ...]` that the tests print, runs the
convergence series listed in SERIES below, and writes docs/validation.md together with the
tables and plots under docs/validation/. Nothing in docs/validation.md is typed by hand:
the narrative lives in this script, the numbers come from the runs.
"""
import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# name, deck, key, values, extra --set overrides, scaling, metric, caption
SERIES = [
    dict(name="poiseuille_bgk_tau0.6", deck="inputs/poiseuille_2d.toml",
         key="geometry.cells_across", values=["8", "16", "32", "64"],
         sets=["fluid.collision=bgk", "fluid.tau=0.6"], scaling="inverse",
         caption="2D Poiseuille, body force, BGK τ = 0.6, halfway bounce-back"),
    dict(name="poiseuille_trt", deck="inputs/poiseuille_2d.toml",
         key="geometry.cells_across", values=["8", "16", "32"],
         sets=[], scaling="inverse",
         caption="2D Poiseuille, TRT Λ = 3/16 (exact to round-off at any resolution)"),
    dict(name="pipe_interpolated", deck="inputs/pipe_3d.toml",
         key="geometry.cells_across", values=["8", "16", "32", "64"],
         sets=["fluid.walls=interpolated"], scaling="inverse",
         caption="3D Hagen–Poiseuille pipe, body force, TRT, interpolated (Bouzidi) wall; "
                 "cells_across = 2R"),
    dict(name="pipe_staircase", deck="inputs/pipe_3d.toml",
         key="geometry.cells_across", values=["8", "16", "32", "64"],
         sets=["fluid.walls=bounce_back"], scaling="inverse",
         caption="3D Hagen–Poiseuille pipe, staircase halfway bounce-back"),
    dict(name="taylor_green", deck="inputs/taylor_green_2d.toml",
         key="geometry.cells_across", values=["16", "32", "64"],
         sets=[], scaling="inverse", caption="2D Taylor–Green vortex decay"),
    dict(name="dem_hertz_collision", deck="inputs/dem_hertz_collision.toml",
         key="particles.time_step.dt",
         values=["5.344e-8", "2.672e-8", "1.336e-8", "6.68e-9", "3.34e-9"],
         sets=["particles.time_step.allow_unsafe=true"], scaling="direct",
         metric="contact_time_error", columns=["steps_per_contact"],
         caption="Elastic Hertz head-on collision: contact duration against the Hertz formula"),
    dict(name="dem_jkr_collision", deck="inputs/dem_jkr_collision.toml",
         key="particles.time_step.dt",
         values=["8e-8", "4e-8", "2e-8", "1e-8", "5e-9", "2.5e-9"],
         sets=["particles.time_step.allow_unsafe=true"], scaling="direct",
         metric="restitution_error", columns=["steps_per_contact"],
         caption="Adhesive JKR collision at 1.5 V_s: restitution against √(1−(V_s/V)²)"),
    dict(name="dem_pulloff", deck="inputs/dem_pulloff.toml",
         key="particles.time_step.dt",
         values=["1.6e-8", "8e-9", "4e-9", "2e-9", "1e-9", "5e-10"],
         sets=["particles.time_step.allow_unsafe=true"], scaling="direct",
         metric="detachment_overlap_error", columns=["steps_per_contact"],
         caption="Quasi-static JKR pull-off: detachment overlap against −δ_c"),
    dict(name="coupling_settling_width", deck="inputs/settling_3d.toml",
         key="coupling.filter_width", values=["1.0e-5", "1.3e-5", "1.6e-5", "2.2e-5", "3.0e-5"],
         sets=[], scaling="direct", metric="settling_error",
         caption="Two-way Stokes settling (d_p = Δx, 32³ periodic, self-induced correction on): "
                 "terminal velocity against Stokes–Hasimoto, over the kernel width σ (m)"),
    dict(name="coupling_settling_width_uncorrected", deck="inputs/settling_3d.toml",
         key="coupling.filter_width", values=["1.0e-5", "1.6e-5", "3.0e-5"],
         sets=["coupling.self_correction=off"], scaling="direct", metric="settling_error",
         caption="The same without the self-induced velocity correction"),
    dict(name="coupling_settling_substeps", deck="inputs/settling_3d.toml",
         key="particles.time_step.dt", values=["1.7e-5", "4.2e-6", "1.0e-6", "8.0e-8"],
         sets=["particles.time_step.allow_unsafe=true"], scaling="direct",
         metric="settling_error",
         caption="Two-way Stokes settling over the DEM step: 1, 4, 17 and 209 sub-steps per "
                 "fluid step (exponential drag integrator)"),
    dict(name="coupling_fixed_bed", deck="inputs/fixed_bed_3d.toml",
         key="geometry.cells_across", values=["8", "12", "16", "24"],
         sets=[], scaling="inverse", metric="fixed_bed_error",
         caption="Fixed bed (15³ frozen spheres, ε = 0.568, Beetstra, σ = 16 µm): pressure drop "
                 "against the closure at the measured superficial velocity, over resolution "
                 "(d_p/Δx = 0.5 … 1.5)"),
]


def parse_validation_line(text):
    """The fields of one `case=<name> error=<e> wall_s=<t> [k=v ...]` line: a value is one
    token or a double-quoted string with spaces (a message: `message="fluid unstable at
    (i, j, k) = ..."` is one field, not a dozen)."""
    return {k: v[1:-1] if v.startswith('"') and v.endswith('"') and len(v) > 1 else v
            for k, v in re.findall(r'(\w+)=("[^"]*"|\S+)', text)}


def run_ctest(build):
    proc = subprocess.run(["ctest", "-L", "validation", "-V", "--timeout", "900"], cwd=build,
                          capture_output=True, text=True)
    rows = []
    for line in proc.stdout.splitlines():
        m = re.search(r"VALIDATION (.*)$", line)
        if not m:
            continue
        fields = parse_validation_line(m.group(1))
        rows.append(fields)
    summary = [l for l in proc.stdout.splitlines() if "tests passed" in l or "tests failed" in l]
    return rows, (summary[-1] if summary else "ctest printed no summary"), proc.returncode


def run_series(s, lbdem, outdir):
    rel = lambda p: os.path.relpath(p, ROOT)  # noqa: E731 - paths in the docs stay relative
    cmd = [sys.executable, "tools/convergence.py", s["deck"],
           "--key", s["key"], "--values", *s["values"], "--lbdem", rel(lbdem),
           "--out", rel(outdir), "--title", s["caption"], "--scaling", s["scaling"]]
    for kv in s["sets"]:
        cmd += ["--set", kv]
    if s.get("metric"):
        cmd += ["--metric", s["metric"]]
    if s.get("columns"):
        cmd += ["--columns", *s["columns"], "--x-column", s["columns"][0]]
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, cwd=ROOT)
    return " ".join(["tools/convergence.py", s["deck"], "--key", s["key"], "--values",
                     *s["values"], "--scaling", s["scaling"]]
                    + [f"--set {kv}" for kv in s["sets"]]
                    + ([f"--metric {s['metric']}"] if s.get("metric") else []))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lbdem", default=str(ROOT / "build/release/lbdem"))
    ap.add_argument("--build", default=str(ROOT / "build/release"))
    ap.add_argument("--skip-ctest", action="store_true")
    ap.add_argument("--skip-series", action="store_true")
    ap.add_argument("--only", nargs="*")
    args = ap.parse_args()

    docs = ROOT / "docs"
    vdir = docs / "validation"
    vdir.mkdir(parents=True, exist_ok=True)
    suite_md = vdir / "suite.md"
    if not args.skip_ctest:
        rows, summary, rc = run_ctest(args.build)
        lines = [f"`ctest -L validation -V` ({summary})", "",
                 "| case | error | wall s | details |", "|---|---|---|---|"]
        for r in rows:
            details = " ".join(f"{k}={v}" for k, v in r.items()
                               if k not in ("case", "error", "wall_s"))
            lines.append(f"| {r.get('case','?')} | {r.get('error','')} | {r.get('wall_s','')} | "
                         f"{details.replace('|', '/')} |")
        suite_md.write_text("\n".join(lines) + "\n")
    series_md = []
    for s in SERIES:
        if args.only and s["name"] not in args.only:
            continue
        out = vdir / s["name"]
        if not args.skip_series:
            cmdline = run_series(s, args.lbdem, out)
            (out / "command.txt").write_text(cmdline + "\n")
    for s in SERIES:
        out = vdir / s["name"]
        if not (out / "convergence.md").exists():
            continue
        cmdline = (out / "command.txt").read_text().strip() if (out / "command.txt").exists() else ""
        series_md.append((out / "convergence.md").read_text()
                         + f"\n![error vs run time](validation/{s['name']}/convergence.png)\n")

    text = [HEADER]
    text.append("## The validation suite\n")
    text.append(suite_md.read_text() if suite_md.exists() else "(not run)\n")
    text.append("\n## Error against run time\n")
    text.append(SERIES_INTRO)
    text += series_md
    extra = docs / "validation_notes.md"
    if extra.exists():
        text.append("\n" + extra.read_text())
    (docs / "validation.md").write_text("\n".join(text))
    print(f"wrote {docs / 'validation.md'}")


HEADER = """# Validation

*Generated by `/usr/bin/python3 tools/validation_report.py` on this project's 2-core machine;
do not edit by hand (notes that are not numbers live in `docs/validation_notes.md`, which the
script appends).*

Every case is a test that asserts against an analytic or reference answer with a tolerance,
and prints its error beside its wall time. The suite runs under CTest label `validation`
(`tools/test.sh -L validation`).
"""

SERIES_INTRO = """Each series below is one `tools/convergence.py` run: the deck is run at each
value of the key, and the table gives cells, steps, wall time, MLUPS, the error against the
analytic answer and the observed order between consecutive rows. The plot shows error
against wall time, the figure of merit when choosing a resolution.
"""

if __name__ == "__main__":
    main()
