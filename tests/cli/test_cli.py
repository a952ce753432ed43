#!/usr/bin/python3
"""End-to-end checks of the lbdem command line: exit codes, error messages naming key and line,
--set, the output folder (run.pvd, frames, series.csv, run.json), atomic files, the watchdog
keeping earlier output, and identical results for 1 and 2 threads.

    test_cli.py LBDEM REPO_ROOT WORKDIR [--only NAME]
"""
import json
import subprocess
import sys
from pathlib import Path

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import LBDEM, ROOT, WORK, case, check, finish, lbdem  # noqa: E402

POISEUILLE = ROOT / "inputs/poiseuille_2d.toml"


def write(name, text):
    path = WORK / name
    path.write_text(text)
    return path


@case
def check_prints_derived_numbers(out):
    p = lbdem("check", POISEUILLE, expect=0)
    for word in ("tau", "dx", "lattice Mach", "Re", "memory"):
        check(word in p.stdout, f"check output lacks {word!r}:\n{p.stdout}")


@case
def unknown_key_names_key_and_line(out):
    text = POISEUILLE.read_text().replace("tau = 0.8", "tau = 0.8\ntua = 0.9")
    deck = write("bad_key.toml", text)
    line = text.splitlines().index("tua = 0.9") + 1
    p = lbdem("check", deck, expect=2)
    check("fluid.tua" in p.stderr and f"bad_key.toml:{line}" in p.stderr,
          f"message should name fluid.tua and line {line}: {p.stderr}")
    check("did you mean fluid.tau" in p.stderr, p.stderr)
    p = lbdem("run", deck, "--out", out / "run", expect=2)
    check(not (out / "run").exists(), "a deck error must not create the output folder")


@case
def wrong_type_and_range(out):
    p = lbdem("check", POISEUILLE, "--set", "fluid.tau=\"slow\"", expect=2)
    check("fluid.tau" in p.stderr and "--set" in p.stderr, p.stderr)
    p = lbdem("check", POISEUILLE, "--set", "fluid.viscosity=-1", expect=2)
    check("fluid.viscosity" in p.stderr and "-1" in p.stderr, p.stderr)


@case
def tau_at_half_refused(out):
    p = lbdem("check", POISEUILLE, "--set", "fluid.tau=0.5")
    check(p.returncode in (2, 3), f"tau = 0.5 must be refused, exit {p.returncode}")
    check("fluid.tau" in p.stderr + p.stdout, p.stderr)


@case
def high_mach_refused(out):
    # body force large enough for a lattice Mach number of about 0.4 in the developed flow
    p = lbdem("check", POISEUILLE, "--set", "fluid.body_force=[1.6e4, 0.0]", expect=3)
    check("Mach" in p.stderr + p.stdout, f"no Mach message: {p.stderr}")
    p = lbdem("run", POISEUILLE, "--set", "fluid.body_force=[1.6e4, 0.0]", "--out", out / "r",
              expect=3)


@case
def run_writes_complete_output(out):
    lbdem("run", POISEUILLE, "--out", out, "--quiet", expect=0)
    for f in ("run.pvd", "series.csv", "run.json", "deck.resolved.toml", "fluid_000000.vti"):
        check((out / f).exists(), f"missing {f}")
    leftovers = [p.name for p in out.iterdir() if ".tmp" in p.name]
    check(not leftovers, f"temporary files left: {leftovers}")
    j = json.loads((out / "run.json").read_text())
    check(j["status"] == "completed", j["status"])
    check(j["results"]["l2_error"] < 1e-8, f"l2_error {j['results']['l2_error']}")
    check(j["timings"]["steps"] > 0 and j["timings"]["wall_s"] > 0, j["timings"])
    # the build names the source revision it was made from (git describe at build time)
    build = j["versions"]["build"]
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                          text=True)
    if head.returncode == 0:
        rev = build.removesuffix("-dirty").rsplit("-g", 1)[-1]
        check(len(rev) >= 12 and head.stdout.strip().startswith(rev),
              f"run.json build {build!r} is not this checkout's HEAD {head.stdout.strip()}")
    else:
        check(build == "unknown", f"outside a git checkout the build is 'unknown', not {build!r}")
    v = lbdem("--version", expect=0)
    check(f"(build {build})" in v.stdout, f"--version should name the build {build}: {v.stdout}")
    pvd = (out / "run.pvd").read_text()
    check(pvd.count("<DataSet") == 3, pvd)
    header = (out / "series.csv").read_text().splitlines()[0]
    check(header.startswith("step,time"), header)
    # the resolved deck reproduces the run
    lbdem("check", out / "deck.resolved.toml", expect=0)


@case
def set_overrides_a_key(out):
    lbdem("run", POISEUILLE, "--out", out, "--quiet", "--set", "geometry.cells_across=16",
          expect=0)
    j = json.loads((out / "run.json").read_text())
    check(j["resolved"]["geometry.cells_across"] == 16, j["resolved"])


@case
def watchdog_stops_unstable_run_and_keeps_output(out):
    # BGK at tau just above 1/2 with a lattice Mach number of 0.27 (warned, not refused):
    # the vortex goes unstable within a few thousand steps.
    args = ["run", ROOT / "inputs/taylor_green_2d.toml", "--out", out, "--quiet",
            "--set", "fluid.collision=bgk", "--set", "fluid.tau=0.5001",
            "--set", "fluid.initial_velocity=150", "--set", "simulation.steps=20000",
            "--set", "output.frames=400", "--set", "simulation.watchdog_every=10"]
    p = lbdem(*args)
    check(p.returncode == 4, f"exit {p.returncode}, expected 4 (watchdog)\n{p.stderr[-1500:]}")
    check("step" in p.stderr and "watchdog" in p.stderr and "node" in p.stderr, p.stderr)
    j = json.loads((out / "run.json").read_text())
    check(j["status"] == "watchdog", j["status"])
    check("step" in j["message"], j["message"])
    frames = sorted(out.glob("fluid_*.vti"))
    check((out / "fluid_000000.vti").exists(), "the first frame must survive")
    check(len(frames) >= 3, "earlier frames and a last snapshot must be there")
    pvd = (out / "run.pvd").read_text()
    check(pvd.count("<DataSet") == len(frames), "run.pvd must list every frame written")
    leftovers = [p.name for p in out.iterdir() if ".tmp" in p.name]
    check(not leftovers, f"temporary files left: {leftovers}")


@case
def thread_count_does_not_change_results(out):
    for t in (1, 2):
        lbdem("run", ROOT / "inputs/channel_inlet_2d.toml", "--out", out / f"t{t}", "--quiet",
              "--threads", t, "--set", "simulation.steps=300", "--set", "output.frames=1",
              expect=0)
    a = (out / "t1/series.csv").read_bytes()
    b = (out / "t2/series.csv").read_bytes()
    check(a == b, "series.csv differs between 1 and 2 threads")
    fa = (out / "t1/fluid_000001.vti").read_bytes()
    fb = (out / "t2/fluid_000001.vti").read_bytes()
    check(fa == fb, "fluid frame differs between 1 and 2 threads")


@case
def dem_deck_runs_and_writes_particles(out):
    deck = ROOT / "inputs/dem_box_agglomeration.toml"
    p = lbdem("run", deck, "--out", out, "--quiet", "--set", "simulation.steps=200",
              "--set", "output.frames=1", expect=0)
    check((out / "particles_000000.vtp").exists(), "missing particles_000000.vtp")
    # The summary gives the particle rate (1000 particles x 200 steps), not "0.00 MLUPS".
    summary = [l for l in p.stdout.splitlines() if l.startswith("lbdem: 200 steps in")]
    check(summary and "particle-steps/s" in summary[0] and "sim/h" in summary[0]
          and "MLUPS" not in summary[0], p.stdout[-500:])
    header = (out / "series.csv").read_text().splitlines()[0]
    check("particles" in header or "n_" in header, header)


@case
def bench_quick_prints_json_fields(out):
    fields = {"fluid": ["lattice", "cells", "threads", "mlups", "bandwidth_gbs", "roofline_mlups",
                        "fraction"],
              "dem": ["n", "fraction", "threads", "particle_steps_per_s"],
              "channel": ["scene", "n", "threads", "sim_s_per_wall_s", "full_case_wall_s",
                          "fluid_share", "neighbors_share", "contacts_share", "coupling_share",
                          "integration_share", "analysis_share", "output_share",
                          "multirate_free_fraction", "multirate_island_fraction",
                          "multirate_island_rejects", "multirate_island_excess"]}
    for what, need in fields.items():
        p = lbdem("bench", what, "--quick", "--json", expect=0)
        rows = [json.loads(l) for l in p.stdout.splitlines() if l.startswith("{")]
        check(rows, f"bench {what} printed no JSON lines:\n{p.stdout[-1000:]}")
        for r in rows:
            missing = [f for f in need if f not in r]
            check(not missing, f"bench {what}: fields {missing} missing in {r}")
            if what == "fluid" and "mlups" in r:
                check(r["mlups"] > 0, r)
            if what == "dem":
                check(r["particle_steps_per_s"] > 0, r)
            if what == "channel":
                check(r["sim_s_per_wall_s"] > 0 and r["full_case_wall_s"] > 0, r)
                shares = sum(v for k, v in r.items() if k.endswith("_share"))
                check(abs(shares - 1) < 0.01, f"shares add up to {shares}: {r}")
                fr = r["multirate_free_fraction"] + r["multirate_island_fraction"]
                check(0 <= r["multirate_island_fraction"] and fr <= 1.0001,
                      f"free and island particle-steps are shares of all: {r}")
        if what == "channel":
            check({r["scene"] for r in rows} == {"channel2d", "pipe3d"}, rows)


@case
def keys_reference_lists_every_module(out):
    p = lbdem("keys", expect=0)
    for t in ("[simulation]", "[geometry]", "[fluid]", "[particles]", "[output]"):
        check(t in p.stdout, f"lbdem keys lacks {t}")


@case
def docs_deck_md_is_up_to_date(out):
    p = subprocess.run(["bash", str(ROOT / "tools/deck_doc.sh"), "--check", str(LBDEM)],
                       capture_output=True, text=True)
    check(p.returncode == 0, p.stdout[-3000:] + p.stderr[-500:])


finish()
