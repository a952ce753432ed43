#!/usr/bin/python3
"""Faults and bad input (issue 19): each defect a fault campaign found, reproduced first and
then held — a full disk, a hang, memory, overflowing numbers, signals outside the time loop,
checkpoint names, other runs in the folder (finished or live), run.json's final status, a huge list of particles,
and the smaller ones. Each case runs the real binary.

    test_faults.py LBDEM REPO_ROOT WORKDIR [--only NAME]
"""
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, str(Path(__file__).resolve().parent))
from harness import LBDEM, ROOT, case, check, finish, lbdem  # noqa: E402

A1 = ROOT / "inputs/paper/quick/2d_A1.toml"  # 2D channel, injection, analysis: 20 steps < 1 s
STEADY = ROOT / "inputs/channel_oneway_2d.toml"  # one-way: develops the flow in set-up
SHORT = ["--set", "simulation.steps=20"]
SANITIZED = b"__asan_init" in LBDEM.read_bytes()  # an AddressSanitizer build (test_sanitizers.sh)
SLOW = 5 if SANITIZED else 1  # its time limits: -O1 with checks is several times slower


def wait_for(path, proc, limit=120):
    """Wait until `path` exists (the run reached that point) or the process ended."""
    t = time.monotonic()
    while not path.exists() and proc.poll() is None and time.monotonic() - t < limit:
        time.sleep(0.05)


def status(out):
    return json.loads((out / "run.json").read_text())["status"]


# 1. A checkpoint write that fails (no space) is a clean exit 1 naming the file, not a
#    segfault at exit (HDF5 used to close the file the failed write left open).
@case
def full_disk_during_checkpoint_is_a_clean_error(out):
    def small_files():  # every file is cut at 1 MB: frames (0.43 MB) pass, the checkpoint (3.4 MB) fails
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (1_000_000, 1_000_000))

    p = lbdem("run", A1, "--out", out / "r", "--quiet", *SHORT,
              "--set", "output.checkpoint_steps=5", preexec=small_files)
    check(p.returncode == 1, f"exit {p.returncode}, expected 1\n{p.stderr[-1500:]}")
    check("checkpoint" in p.stderr and "File too large" in p.stderr, p.stderr[-1500:])
    check(status(out / "r").startswith("failed: cannot write checkpoint"), status(out / "r"))
    check(not (out / "r/checkpoint.h5.tmp").exists(), "the failed write left its temporary")


# 2. An analysis interval far below the loop step used to loop forever (next_ += every).
@case
def tiny_analysis_interval_runs_every_step(out):
    for every in ("1e-20", "1e-320"):
        p = lbdem("run", A1, "--out", out / every, "--quiet", *SHORT,
                  "--set", f"analysis.every={every}", expect=0, timeout=60)
        check("analysis.every" in p.stderr and "every loop step" in p.stderr, p.stderr)


# 3. Refusal by memory: the estimate against what the process may use, before allocating;
#    check of a huge grid is quick (nothing allocated).
@case
def memory_estimate_refused_above_the_limit(out):
    p = lbdem("check", ROOT / "inputs/settling_3d.toml", "--set", "geometry.cells_across=1000",
              expect=3)
    check("geometry.cells_across" in p.stderr and "MiB" in p.stderr, p.stderr)
    p = lbdem("run", ROOT / "inputs/settling_3d.toml", "--set", "geometry.cells_across=1000",
              "--out", out / "r", expect=3)
    check(not (out / "r").exists(), "a refused run must not create its folder")

    def two_gib():
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))

    # ~2.6 GiB on a machine of any size: refused under ulimit -v 2 GiB, naming the limit
    # (not with AddressSanitizer, whose shadow memory needs an unlimited address space)
    if not SANITIZED:
        p = lbdem("check", ROOT / "inputs/settling_3d.toml", "--set",
                  "geometry.cells_across=150", preexec=two_gib)
        check(p.returncode == 3 and "ulimit -v" in p.stderr, f"exit {p.returncode}\n{p.stderr}")
    p = lbdem("check", ROOT / "inputs/poiseuille_2d.toml", "--set",
              "geometry.cells_across=50000", expect=3)
    check(p.wall < SLOW * 10, f"check of a 5e9-node grid took {p.wall:.1f} s")


# 4. coupling.filter_width beyond what 64 passes give is refused (it overflowed to -2^31).
@case
def filter_width_beyond_the_pass_limit_refused(out):
    for w in ("1", "1e-3"):
        p = lbdem("check", A1, "--set", f"coupling.filter_width={w}", expect=2)
        check("coupling.filter_width" in p.stderr and "64" in p.stderr, p.stderr)


# 5. checkpoint_every beyond the run's end is no checkpoint, not one every step.
@case
def huge_checkpoint_interval_writes_none(out):
    lbdem("run", A1, "--out", out, "--quiet", *SHORT, "--set", "output.checkpoint_every=1e308",
          "--set", "output.checkpoint_at_end=false", expect=0)
    check(not (out / "checkpoint.h5").exists(), "a checkpoint was written")


# 7. Signals outside the time loop: exit 5, run.json "interrupted"; SIGINT inherited as
#    ignored still stops; a second signal ends the run at once and run.json says so.
@case
def signal_during_set_up_is_exit_5(out):
    p = subprocess.Popen([str(LBDEM), "run", STEADY, "--out", out / "dev", "--quiet",
                          "--set", "coupling.steady_tolerance=1e-15"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(out / "dev/run.json", p)  # written before the development, which takes minutes
    time.sleep(0.5)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    check(p.returncode == 5, f"exit {p.returncode}, expected 5\n{err}")
    check("development" in err, err)
    check(status(out / "dev") == "interrupted", status(out / "dev"))
    check(not (out / "dev/checkpoint.h5").exists(), "no state to save before the first step")


@case
def sigint_ignored_by_the_parent_still_stops(out):
    # a background job of a script inherits SIGINT ignored: in set-up and in the loop alike
    for where, deck, sets, saved in (
            ("set-up", STEADY, ["--set", "coupling.steady_tolerance=1e-15"], False),
            ("loop", A1, ["--set", "simulation.end_time=10"], True)):
        p = subprocess.Popen([str(LBDEM), "run", deck, "--out", out / where, "--quiet", *sets],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
        if saved:  # in the loop: frame 0 is written just before it
            wait_for(out / where / "particles_000000.vtp", p)
            time.sleep(0.5)
        else:  # in set-up: run.json is written before the development starts
            wait_for(out / where / "run.json", p)
            time.sleep(1.0)
        p.send_signal(signal.SIGINT)
        try:
            _, err = p.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            p.kill()
            raise AssertionError(f"{where}: SIGINT did not stop the run")
        check(p.returncode == 5, f"{where}: exit {p.returncode}, expected 5\n{err}")
        check(status(out / where) == "interrupted", status(out / where))
        check((out / where / "checkpoint.h5").exists() == saved, f"{where}: checkpoint")


@case
def second_signal_ends_the_run_and_says_so(out):
    p = subprocess.Popen([str(LBDEM), "run", A1, "--out", out, "--quiet",
                          "--set", "simulation.end_time=10"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    wait_for(out / "particles_000000.vtp", p)
    time.sleep(0.5)
    p.send_signal(signal.SIGINT)
    time.sleep(0.02)
    p.send_signal(signal.SIGINT)
    p.communicate(timeout=60)
    check(p.returncode in (-signal.SIGINT, 5), f"exit {p.returncode}")
    if p.returncode == -signal.SIGINT:
        check(status(out) == "failed: killed by a second SIGINT/SIGTERM", status(out))
    else:  # the first signal's checkpoint finished before the second arrived
        check(status(out) == "interrupted", status(out))


# 8. check refuses what run refuses: both keys of an either/or pair.
@case
def check_refuses_both_checkpoint_keys(out):
    p = lbdem("check", A1, "--set", "output.checkpoint_every=1e-3",
              "--set", "output.checkpoint_steps=10", expect=2)
    check("output.checkpoint_steps" in p.stderr and "either" in p.stderr, p.stderr)


# 9. output.checkpoint_file: a plain .h5 name that no output of the run has.
@case
def checkpoint_file_names_validated(out):
    for name in ("fluid_000000.vti", "run.json", "series.csv", "../escape.h5", "/tmp/abs.h5",
                 "sub/dir/c.h5", "", ".", "aggregates.csv", "x" * 250 + ".h5"):
        p = lbdem("run", A1, "--out", out / "r", "--quiet", *SHORT,
                  "--set", f'output.checkpoint_file="{name}"', expect=2)
        check("output.checkpoint_file" in p.stderr, p.stderr)
        check(not (out / "r").exists(), f"{name!r}: a refused deck created the output folder")
        p = lbdem("check", A1, "--set", f'output.checkpoint_file="{name}"', expect=2)
    lbdem("run", A1, "--out", out / "ok", "--quiet", *SHORT,
          "--set", 'output.checkpoint_file="state.h5"', expect=0)
    check((out / "ok/state.h5").exists(), "state.h5 not written")


# 10. Other runs in the folder: a fresh run leaves none of an earlier run's frames; a restart
#     into another folder brings the frames before the checkpoint (linked or copied).
@case
def folder_shows_one_run(out):
    lbdem("run", A1, "--out", out / "a", "--quiet", "--set", "simulation.steps=400",
          "--set", "output.frames=8", expect=0)
    p = lbdem("run", A1, "--out", out / "a", "--quiet", "--set", "simulation.steps=200",
              "--set", "output.frames=2", expect=0)
    frames = sorted(f.name for f in (out / "a").glob("*_0*.vt?"))
    check(frames == [f"{k}_{i:06d}.{e}" for k, e in (("fluid", "vti"), ("particles", "vtp"))
                     for i in range(3)], frames)
    check("earlier run" in p.stderr, p.stderr)
    pvd = (out / "a/run.pvd").read_text()
    check(pvd.count("<DataSet") == 6, pvd)
    lbdem("run", A1, "--out", out / "b", "--quiet", "--set", "simulation.steps=300",
          "--set", "output.frames=2", "--restart", out / "a/checkpoint.h5", expect=0)
    pvd = (out / "b/run.pvd").read_text()
    listed = [l.split('file="')[1].split('"')[0] for l in pvd.splitlines() if 'file="' in l]
    check(len(listed) >= 6, pvd)
    missing = [f for f in listed if not (out / "b" / f).exists()]
    check(not missing, f"run.pvd lists frames that are not there: {missing}")


@case
def users_files_of_the_same_names_are_kept(out):
    # a folder no lbdem run wrote: nothing is removed, whatever the names
    out.mkdir(exist_ok=True)
    mine = [out / "profiles.csv", out / "fluid_000007.vti", out / "aggregates.csv"]
    for f in mine:
        f.write_text("the user's")
    lbdem("run", ROOT / "inputs/poiseuille_2d.toml", "--out", out, "--quiet", expect=0)
    check(all(f.exists() for f in mine), [f.name for f in mine if not f.exists()])


# 11. check refuses what the watchdog would stop at its first check.
@case
def check_refuses_what_the_watchdog_stops(out):
    p = lbdem("check", ROOT / "inputs/paper/quick/2d_A2.toml", "--set", "fluid.tau=10",
              expect=3)
    check("fluid.tau" in p.stderr and "watchdog" in p.stderr, p.stderr)


# 13. The list-mode overlap check is O(N): 210 000 listed particles pass check quickly.
def list_deck(path, n=210_000):
    """A deck of n listed 10 µm spheres on a cubic lattice 12 µm apart (216 000 sites)."""
    side, s = 60, 12e-6  # 216 000 sites of a cubic lattice, 12 µm apart, 10 µm spheres
    pos = []
    for k in range(n):
        i, j, l = k // (side * side), (k // side) % side, k % side
        pos += [7e-6 + s * i, 7e-6 + s * j, 7e-6 + s * l]
    L = side * s + 2e-6
    path.write_text(f"""[simulation]
dimension = 3
steps = 1
[geometry]
shape = "box"
length = {L}
height = {L}
width = {L}
cells_across = 10
[output]
vtk = false
[particles]
diameter = 10.0e-6
density = 2600.0
effective_modulus = 6.5e6
surface_energy = 8.29e-5
[particles.init]
mode = "list"
positions = [{", ".join(f"{v:.9g}" for v in pos)}]
""")
    return pos


@case
def huge_particle_list_checks_quickly(out):
    deck = out / "list.toml"
    pos = list_deck(deck)
    p = lbdem("check", deck, expect=0, timeout=600)
    check(p.wall < SLOW * 30, f"check took {p.wall:.1f} s")  # O(N²) took 99 s on main
    # and an overlap is still found, naming the pair
    pos[3:6] = [pos[0] + 5e-6, pos[1], pos[2]]
    text = deck.read_text().split("positions = ")[0]
    deck.write_text(text + f"positions = [{', '.join(f'{v:.9g}' for v in pos)}]\n")
    p = lbdem("check", deck, expect=2, timeout=600)
    check("particles 0 and 1 overlap" in p.stderr, p.stderr[-500:])


# 14. The smaller ones.
@case
def absurd_small_values_refused(out):
    for kv in ("analysis.reference_count=1e-320", "particles.inject.solid_fraction=1e-320"):
        p = lbdem("check", A1, "--set", kv, expect=2)
        check(kv.split("=")[0] in p.stderr, p.stderr)


@case
def command_line_mistakes(out):
    p = lbdem("run", A1, "--quiet", "--out", "", *SHORT, expect=2)
    check("--out" in p.stderr, p.stderr)
    p = lbdem("check", A1, "--set", "fluid.tau=0.8\n0.9", expect=2)
    check("line break" in p.stderr, p.stderr)
    p = lbdem("check", A1, "--set", "nosuch.key=1", expect=2)
    check("(--set)" in p.stderr and "deck.toml:0" not in p.stderr and ":0)" not in p.stderr,
          p.stderr)
    p = lbdem("check", "/dev/zero", expect=2, timeout=30)
    check("NUL" in p.stderr, p.stderr)
    p = lbdem("run", A1, "--out", out / "t", "--quiet", "--threads", "1000", *SHORT, expect=2)
    check("--threads" in p.stderr and "at most" in p.stderr, p.stderr)
    more = len(os.sched_getaffinity(0)) + 1  # oversubscribed: runs, with a warning
    p = lbdem("run", A1, "--out", out / "t", "--quiet", "--threads", more, *SHORT, expect=0)
    check("--threads" in p.stderr and "processors" in p.stderr, p.stderr)
    p = lbdem("check", A1, "--set", "simulation.end_time=0.1", "--set", "analysis.start=1")
    check("analysis.start" in p.stdout + p.stderr, p.stdout[-500:] + p.stderr)


# Found by tools/fuzz_decks.py after the list above was fixed.
@case
def resolved_deck_reads_back(out):
    # a --set of one key of an either/or pair replaces the deck's other; strings are escaped
    lbdem("run", A1, "--out", out / "r", "--quiet", *SHORT,
          "--set", r'output.checkpoint_file="a\\b \"q\".h5"', expect=0)
    p = lbdem("check", out / "r/deck.resolved.toml", expect=0)
    import tomllib
    d = tomllib.loads((out / "r/deck.resolved.toml").read_text())
    check(d["simulation"]["steps"] == 20 and "end_time" not in d["simulation"], d["simulation"])
    check(d["output"]["checkpoint_file"] == r'a\b "q".h5', d["output"])
    j = json.loads((out / "r/run.json").read_text())
    check("simulation.end_time" not in j["resolved"], "run.json lists the replaced end_time")
    p = lbdem("check", A1, "--set", r'output.checkpoint_file="cp\u0000.h5"', expect=2)
    check("control character" in p.stderr, p.stderr)


@case
def non_finite_derived_numbers_refused(out):
    p = lbdem("check", ROOT / "inputs/dem_hertz_collision.toml",
              "--set", "particles.effective_modulus=1e-300", expect=3)
    check("not a finite number" in p.stderr, p.stderr)


@case
def signal_while_the_deck_is_read_is_exit_5(out):
    # SIGTERM while lbdem reads a large deck (210 000 listed particles) or builds its scene,
    # before run()'s set-up: the handler is installed at main's start, the run ends with exit 5
    # (the previous binary installed it at the time loop and died by the signal)
    deck = out / "list.toml"
    list_deck(deck)
    p = subprocess.Popen([str(LBDEM), "run", deck, "--out", out / "r", "--quiet",
                          "--set", "simulation.steps=1000000"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    # after the process started (a signal during the dynamic loader's work is the default
    # action, before any code of ours), while it reads the deck or builds the scene
    time.sleep(1.0)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=600)
    check(p.returncode == 5, f"exit {p.returncode}, expected 5\n{err[-1000:]}")
    if (out / "r/run.json").exists():
        check(status(out / "r") == "interrupted", status(out / "r"))


@case
def killed_runs_temporaries_are_cleaned(out):
    out.mkdir(exist_ok=True)
    dead = out / ".series.csv.tmp.999999999"  # beyond any pid
    dead.write_text("half")
    (out / "checkpoint.h5.tmp").write_text("half")
    mine = out / "notes.txt"
    mine.write_text("the user's")
    lbdem("run", A1, "--out", out, "--quiet", *SHORT, expect=0)
    check(not dead.exists() and not (out / "checkpoint.h5.tmp").exists(), "temporaries left")
    check(mine.exists(), "a file of the user's was removed")


# A second run into the folder of a live run was not refused: the seed ensembles' tool started
# two runs into one folder and both wrote series.csv and checkpoint.h5 (found in
# tools/paper_report.py --seeds). The folder is locked for the life of a run.
@case
def second_run_into_a_live_runs_folder_is_refused(out):
    p = subprocess.Popen([str(LBDEM), "run", A1, "--out", out / "r", "--quiet",
                          "--set", "simulation.steps=100000000"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        wait_for(out / "r/run.json", p)
        first = (out / "r/run.json").read_text()
        q = lbdem("run", A1, "--out", out / "r", "--quiet", *SHORT)
        check(q.returncode == 3, f"exit {q.returncode}, expected 3 (refused)\n{q.stderr[-800:]}")
        check("another lbdem run is writing" in q.stderr and f"pid {p.pid}" in q.stderr,
              q.stderr[-800:])
        check((out / "r/run.json").read_text() == first, "the live run's run.json was rewritten")
    finally:
        p.send_signal(signal.SIGTERM)
        try:
            p.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            p.kill()
            p.communicate()
    lbdem("run", A1, "--out", out / "r", "--quiet", *SHORT, expect=0)  # the lock went with it



# run.json said "running" after a failed run (found by tools/fuzz_decks.py, seed 122502, mutant
# 1916): under a 4 kB file-size limit the run.json of the start fits and the final one (with
# its results, 10 kB) does not. The status alone is written then, and it matches the exit.
@case
def run_json_too_large_for_the_disk_keeps_its_status(out):
    def tiny_files():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))

    p = lbdem("run", ROOT / "inputs/dem_sliding.toml", "--out", out / "r", "--quiet",
              "--set", "simulation.steps=3", preexec=tiny_files)
    check(p.returncode == 1, f"exit {p.returncode}, expected 1\n{p.stderr[-1500:]}")
    st = status(out / "r")
    check(st.startswith("failed: "), f"run.json status {st!r} after exit 1")
    check("could not write" in p.stderr and "status alone" in p.stderr, p.stderr[-1500:])


finish()
