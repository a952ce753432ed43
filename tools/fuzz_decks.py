#!/usr/bin/python3
"""Fuzz lbdem's input handling: mutate the shipped decks (inputs/*.toml, inputs/paper/**/*.toml),
their `--set` values and the command line, run `lbdem check` and a few steps of `lbdem run`
under a time and a memory limit, and classify every outcome.

    tools/fuzz_decks.py [--lbdem build/release/lbdem] [--seed 1] [--count 200] [--jobs 2]
                        [--timeout 20] [--mem-gib 4] [--only I[,J...]] [--work DIR] [--keep]
                        [--fail-on crashed,hung,silent,overwrite,lied] [--json FILE]

Mutant i is a pure function of (seed, i): `--only I` replays it alone. Values come from the
schema (`lbdem keys`): at and beyond every range edge, the specials 1e308, 1e-320, 5e-324, -0,
nan, inf, integer overflow, wrong types, unicode, either/or pairs set together, paths for
output.checkpoint_file and --out (inside the mutant's sandbox only), --threads, --restart with
unusable files, broken deck text (truncated, invalid UTF-8, duplicate keys, deep nesting),
a small file-size limit (a full disk: SIGXFSZ ignored, writes fail with EFBIG) and SIGINT/SIGTERM
during the run.

Outcome classes (the first five are OK, the rest are defects):
  refused    exit 2/3 with a message that names a key, a path or an option
  ran        exit 0; no NaN/Inf in the CSV files, run.json or the check output; run.json agrees
  stopped    exit 4 (watchdog) or 5 (interrupted, after a signal) with a matching run.json
  error      exit 1 with a clear message (an I/O fault: full disk, unusable --out)
  slow       a timeout on a key that legitimately makes the run long (a resolution, a tolerance)
  unclear    exit 1/2/3 whose message names nothing (reported, fails with --fail-on unclear)
  crashed    death by a signal, a sanitizer report, an exit code outside 0-5, exit 1 without a
             clear message (std::bad_alloc, terminate, an empty message)
  hung       the time limit passed
  silent     exit 0 with NaN/Inf in the output
  overwrite  a file written outside --out, a file of the run (run.json, a frame, series.csv, the
             deck) overwritten or shared with the checkpoint, a file that was there changed
  lied       run.json disagrees with the exit code ("running" after the process ended), a
             location `deck.toml:0`, conflicting keys accepted, check and run disagree

Exit code: 1 when any mutant is in a --fail-on class, else 0.
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import re
import resource
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
import random
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OK_CLASSES = ("ran", "refused", "stopped", "error", "slow")
BAD_CLASSES = ("unclear", "crashed", "hung", "silent", "overwrite", "lied")
ALL_CLASSES = OK_CLASSES + BAD_CLASSES
RANK = {c: i for i, c in enumerate(ALL_CLASSES)}  # the worst phase decides a mutant's class

# Decks whose `run --set simulation.steps=3` finishes in a second or two (measured on 2 cores):
# their mutants also run a few steps. The others (3D pipes, the paper's full decks, long steady
# developments) are checked only, unless --run-all.
RUN_DECKS = {
    "poiseuille_2d", "taylor_green_2d", "brinkman_2d", "channel_inlet_2d", "dem_box_agglomeration",
    "dem_channel_flow", "dem_equilibrium", "dem_freeze_wall", "dem_hertz_collision",
    "dem_jkr_collision", "dem_jkr_impact", "dem_jkr_wall_impact", "dem_pulloff", "dem_sliding",
    "dem_wall_collision", "duct_3d", "fixed_bed_3d", "pipe_3d", "pipe_inlet_3d", "settling_3d",
    "quick/2d_A1", "quick/2d_A2", "quick/2d_A3", "quick/2d_A4", "quick/2d_B1", "quick/2d_B2",
    "quick/2d_B3", "quick/2d_B4", "quick/2d_C1", "quick/2d_C2", "quick/2d_C3", "quick/2d_C4",
    "quick/3d_D1", "quick/3d_D2",
}
RUN_STEPS = 3
# A timeout after a mutation of these keys may be a legitimately long run, not a hang.
COST_KEYS = {
    "geometry.cells_across", "coupling.steady_tolerance", "coupling.steady_max_steps",
    "particles.init.count", "particles.init.solid_fraction", "particles.init.max_attempts",
    "particles.inject.max_attempts", "particles.inject.rate", "particles.inject.solid_fraction",
    "particles.time_step.dt", "particles.time_step.safety", "particles.time_step.allow_unsafe",
    "particles.diameter", "particles.polydispersity", "particles.init.region_lo",
    "particles.init.region_hi", "geometry.length", "geometry.height", "geometry.width",
    "geometry.radius", "fluid.viscosity", "fluid.tau", "fluid.density", "particles.density",
    "particles.youngs_modulus", "particles.effective_modulus", "particles.time_step.impact_speed",
    "analysis.size_classes", "analysis.profile_bins", "simulation.steps", "simulation.end_time", "fluid.initial",
    "coupling.fluid_field", "particles.time_step.multirate", "particles.neighbor.skin",
    "particles.inject.slab", "particles.surface_energy", "particles.restitution",
    "particles.poisson_ratio", "particles.walls.surface_energy", "particles.contact.normal",
}
EITHER = [("simulation.end_time", "simulation.steps"), ("output.every", "output.frames"),
          ("output.checkpoint_every", "output.checkpoint_steps"),
          ("particles.youngs_modulus", "particles.effective_modulus"),
          ("coupling.filter_passes", "coupling.filter_width"),
          ("porosity.permeability", "porosity.grain_diameter")]
# (particles.inject.rate and solid_fraction are not a pair: φ is required, the rate replaces
# only the mean-flux rate φQ/V_p; φ still gives the ideal count of the analysis)
EITHER_VALUES = {"simulation.end_time": "1e-6", "simulation.steps": "3", "output.every": "1e-6",
                 "output.frames": "2", "output.checkpoint_every": "1e-6",
                 "output.checkpoint_steps": "2", "particles.youngs_modulus": "1e7",
                 "particles.effective_modulus": "6.5e6", "coupling.filter_passes": "1",
                 "coupling.filter_width": "1e-5", "porosity.permeability": "1e-10",
                 "porosity.grain_diameter": "1e-4", "particles.inject.rate": "1000",
                 "particles.inject.solid_fraction": "0.05"}
RUN_FILES = re.compile(r"^(run\.json|run\.pvd|series\.csv|deck\.resolved\.toml|aggregates\.csv|"
                       r"crossings\.csv|profiles\.csv|pressure\.csv|fluid_profile\.csv|"
                       r"fluid_\d+\.vti|particles_\d+\.vtp)$")
SANITIZER = re.compile(r"ERROR: AddressSanitizer|ERROR: LeakSanitizer|runtime error:|"
                       r"UndefinedBehaviorSanitizer|ThreadSanitizer|==\d+==ERROR")
UNCLEAR1 = re.compile(r"bad_alloc|std::|terminate called|what\(\)|Assertion|assert|"
                      r"Segmentation|core dumped|internal error|logic_error", re.I)
NONFINITE = re.compile(r"(?<![\w.])[-+]?(nan|inf|infinity)(?![\w.])", re.I)
SPECIAL_FLOATS = ["1e308", "-1e308", "1.7976931348623157e308", "1e-320", "-1e-320", "5e-324",
                  "1e-300", "0.0", "-0.0", "-0", "0", "nan", "+nan", "-nan", "inf", "-inf",
                  "+inf", "1e999", "-1e999", "1e-999", "2.2250738585072014e-308", "1e30", "1e-30"]
SPECIAL_INTS = ["0", "-1", "-0", "2147483647", "2147483648", "4294967296", "4294967297",
                "9223372036854775807", "9223372036854775808", "-9223372036854775808",
                "-9223372036854775809", "99999999999999999999999", "1.5", "3.0", "1e308",
                "0x7fffffff", "0o777", "1_000", "nan", "inf"]
WRONG_TYPES = ['"x"', '""', "true", "false", "[]", "[1, 2]", "[[1]]", '"µ"', '"日本"',
               '{ a = 1 }', "1979-05-27T07:32:00Z", '"1e308"', "'raw'", '"a\\nb"', '"\\u0000"']
STRINGS = ['""', '" "', '"none "', '"NONE"', '"µm"', '"日本語"', '"\\u0000"', '"a\\nb"',
           '"' + "x" * 5000 + '"', '"../../x"', "3", "true", "[]", '"trt\\u0000"', "'bgk'",
           '"\\ud800"', '"é"']
PATHS = ["run.json", "series.csv", "run.pvd", "fluid_000000.vti", "particles_000000.vtp",
         "deck.resolved.toml", "fluid_profile.csv", "aggregates.csv", ".", "..", "", "/",
         "../escape.h5", "../../escape.h5", "../../../escape.h5", "sub/dir/cp.h5", "cp.h5/",
         "ABS/abs_cp.h5", "ABS", "x" * 300 + ".h5", "ü ß 日本.h5", "cp\nnewline.h5",
         "cp.h5.tmp", "checkpoint.h5", "-", " ", "~/cp.h5", "CANARY", "DECK", "cp\u0000.h5"]
OUTS = ["", ".", "..", "new/nested/deep/out", "CANARY", "EXISTING", "ü ß 日本", "x" * 300,
        "out\nline", "DECKDIR", "-", "--quiet", "a/../b", "./o/../o"]


# ----------------------------------------------------------------------------------------------
# The schema, from `lbdem keys` (Markdown tables: key | type | unit | default | range | meaning).

def load_keys(lbdem):
    try:
        text = subprocess.run([lbdem, "keys"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        text = ""
    if "## `[" not in text:
        text = (ROOT / "docs/deck.md").read_text()
    keys, table = {}, None
    for line in text.splitlines():
        m = re.match(r"^## `\[([^\]]+)\]`", line)
        if m:
            table = m.group(1)
            continue
        if table and line.startswith("| `"):
            cols = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            if len(cols) < 5:
                continue
            name = cols[0].strip("`")
            keys[f"{table}.{name}"] = parse_range(cols[1], cols[4].replace("\\|", "|"), cols[3])
    return keys


def parse_range(typ, rng, default):
    spec = {"type": typ, "lo": None, "hi": None, "lo_open": False, "hi_open": False,
            "enum": None, "len": None, "default": default.strip("`")}
    for part in (p.strip() for p in rng.split(";")):
        m = re.match(r"length (\d+)[–-](\d+)", part)
        if m:
            spec["len"] = (int(m.group(1)), int(m.group(2)))
            continue
        m = re.match(r"length (\d+)$", part)
        if m:
            spec["len"] = (int(m.group(1)), int(m.group(1)))
            continue
        m = re.match(r"([\[(])\s*([-+0-9.e]+)\s*,\s*([-+0-9.e]+)\s*([\])])", part)
        if m:
            spec["lo"], spec["hi"] = float(m.group(2)), float(m.group(3))
            spec["lo_open"], spec["hi_open"] = m.group(1) == "(", m.group(4) == ")"
            continue
        m = re.match(r"(>|≥)\s*([-+0-9.e]+)", part)
        if m:
            spec["lo"], spec["lo_open"] = float(m.group(2)), m.group(1) == ">"
            continue
        if "|" in part:
            spec["enum"] = [w.strip() for w in part.split("|")]
    return spec


def fmt_num(x, integer):
    if integer and float(x).is_integer() and abs(x) < 2**64:
        return str(int(x))
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(float(x))


def edge_values(spec, integer):
    """Values at, just inside and just beyond the range edges."""
    out = []
    for edge, below in ((spec["lo"], True), (spec["hi"], False)):
        if edge is None:
            continue
        out.append(fmt_num(edge, integer))
        if integer:
            out += [fmt_num(edge - 1 if below else edge + 1, True),
                    fmt_num(edge + 1 if below else edge - 1, True)]
        else:
            outward, inward = (-math.inf, math.inf) if below else (math.inf, -math.inf)
            out += [fmt_num(math.nextafter(edge, outward), False),
                    fmt_num(math.nextafter(edge, inward), False),
                    fmt_num(edge - 1e-9 * max(1, abs(edge)) if below
                            else edge + 1e-9 * max(1, abs(edge)), False)]
    return out


def inside_values(spec, default):
    """Accepted but extreme: tiny and huge values of an open range, the ends of a closed one."""
    lo, hi = spec["lo"], spec["hi"]
    if lo is not None and hi is None:
        base = [5e-324, 1e-320, 1e-300, 1e-30, 1e-12, 1e12, 1e30, 1e300, 1.7976931348623157e308]
        vals = [lo + v for v in base] + [lo]
    elif lo is not None and hi is not None:
        vals = [lo, hi, (lo + hi) / 2, lo + (hi - lo) * 1e-12, hi - (hi - lo) * 1e-12]
    else:
        vals = [-1e308, -1e-320, 1e-320, 1e308, 0.0, -0.0]
    if default is not None:
        vals += [default * f for f in (1e-12, 1e-6, 1e6, 1e12)]
    return [v for v in vals if math.isfinite(v) and (lo is None or v >= lo)
            and (hi is None or v <= hi)]


def value_for(spec, key, rng):
    typ = spec["type"]
    r = rng.random()
    if typ == "number":
        try:
            d = float(spec["default"])
        except ValueError:
            d = None
        if r < 0.25:
            return rng.choice(SPECIAL_FLOATS)
        if r < 0.5 and edge_values(spec, False):
            return rng.choice(edge_values(spec, False))
        if r < 0.85 and inside_values(spec, d):
            return fmt_num(rng.choice(inside_values(spec, d)), False)
        if r < 0.9:
            return fmt_num((d or 1.0) * rng.choice([-1, 10, 0.1, 1e20, 1e-20]), False)
        return rng.choice(WRONG_TYPES + SPECIAL_INTS[:4])
    if typ == "integer":
        if r < 0.4:
            return rng.choice(SPECIAL_INTS)
        if r < 0.8 and edge_values(spec, True):
            return rng.choice(edge_values(spec, True))
        if r < 0.9:
            return str(rng.choice([1, 2, 3, 7, 10, 64]))
        return rng.choice(WRONG_TYPES + SPECIAL_FLOATS[:6])
    if typ == "string":
        if key == "output.checkpoint_file":
            return '"' + rng.choice(PATHS).replace("\\", "\\\\").replace("\n", "\\n")\
                .replace('"', '\\"').replace("\u0000", "\\u0000") + '"'
        if spec["enum"] and r < 0.4:
            return '"' + rng.choice(spec["enum"]) + '"'
        if spec["enum"] and r < 0.55:
            return '"' + rng.choice(spec["enum"]).upper() + '"'
        return rng.choice(STRINGS + WRONG_TYPES[2:8])
    if typ == "boolean":
        return rng.choice(["true", "false", "1", "0", '"true"', "yes", "True", "[true]"])
    if typ.startswith("array"):
        lo, hi = spec["len"] or (0, 4)
        n = rng.choice([0, lo, hi, max(0, lo - 1), hi + 1, 100, 3])
        strings = "strings" in typ
        if strings:
            pool = (spec["enum"] or ["x"]) + ["", "µ", "X", "w"]
            elems = [f'"{rng.choice(pool)}"' for _ in range(n)]
        else:
            pool = SPECIAL_FLOATS + edge_values(spec, False) + ["1e-5", "0.5", "1"]
            elems = [rng.choice(pool) for _ in range(n)]
        if rng.random() < 0.15:
            return rng.choice(['"x"', "1.0", "[[1, 2]]", '[1, "a"]', "[" * 50 + "]" * 50,
                               "[" + ", ".join(["1e-6"] * 10000) + "]"])
        return "[" + ", ".join(elems) + "]"
    return rng.choice(WRONG_TYPES)


# ----------------------------------------------------------------------------------------------
# Mutants: a pure function of (seed, index).

def shipped_decks():
    decks = sorted(ROOT.glob("inputs/*.toml")) + sorted(ROOT.glob("inputs/paper/**/*.toml"))
    return [d for d in decks if d.is_file()]


def deck_id(path):
    rel = path.relative_to(ROOT / "inputs").with_suffix("")
    return str(rel).replace("paper/", "")


def deck_tables(text):
    return {m.group(1) for m in re.finditer(r"^\s*\[([^\]\[]+)\]", text, re.M)}


def mutate_text(text, rng):
    lines = text.split("\n")
    body = [i for i, l in enumerate(lines) if "=" in l and not l.lstrip().startswith("#")]
    op = rng.choice(["delete", "duplicate", "truncate", "bytes", "value", "nest", "longline",
                     "bom_crlf", "dup_table", "unicode_key", "table_value"])
    if op == "delete" and body:
        i = rng.choice(body)
        desc = f"deleted line {i + 1}: {lines[i].strip()[:40]}"
        key = lines[i].partition("=")[0].strip()
        del lines[i]
        return "\n".join(lines), desc, key
    if op == "duplicate" and body:
        i = rng.choice(body)
        lines.insert(i + 1, lines[i])
        return "\n".join(lines), f"duplicated line {i + 1}", None
    if op == "truncate":
        n = rng.randrange(len(text))
        return text[:n], f"truncated at char {n}", None
    if op == "bytes":
        n = rng.randrange(len(text))
        junk = rng.choice(["\x00", "\xff", "\ufffd", "\x1b[2J", "\u202e", "\\", '"', "'''",
                           "[", "=", "\t\r"])
        return text[:n] + junk + text[n:], f"inserted {junk!r} at char {n}", None
    if op == "value" and body:
        i = rng.choice(body)
        k, _, _ = lines[i].partition("=")
        v = rng.choice(SPECIAL_FLOATS + SPECIAL_INTS + WRONG_TYPES)
        lines[i] = f"{k}= {v}"
        return "\n".join(lines), f"line {i + 1}: {k.strip()} = {v}", k.strip()
    if op == "nest":
        n = rng.choice([100, 1000, 10000, 100000])
        return text + f"\n[nest]\nx = {'[' * n}{']' * n}\n", f"nested array depth {n}", None
    if op == "longline":
        n = rng.choice([10**5, 10**6])
        return text.replace("[simulation]", f"[simulation]\n# {'x' * n}", 1), f"comment of {n} B", None
    if op == "bom_crlf":
        return "\ufeff" + text.replace("\n", "\r\n"), "BOM and CRLF", None
    if op == "dup_table":
        t = rng.choice(sorted(deck_tables(text)) or ["simulation"])
        return text + f"\n[{t}]\n", f"table [{t}] twice", None
    if op == "unicode_key":
        return text.replace("[simulation]", "[simulation]\nstéps = 3", 1), "unicode key", None
    t = rng.choice(sorted(deck_tables(text)) or ["fluid"])
    return text + f"\n{t.split('.')[0]} = 1\n", f"table {t} given as a value", None


def make_mutant(seed, index, decks, keys, run_all):
    rng = random.Random(f"{seed}/{index}")
    light = [d for d in decks if deck_id(d) in RUN_DECKS]
    deck = rng.choice(light if light and rng.random() < 0.75 else decks)
    did = deck_id(deck)
    runs = run_all or did in RUN_DECKS
    text = deck.read_text()
    m = {"index": index, "deck": str(deck), "deck_id": did, "text": None, "sets": [],
         "cli": [], "out": "o/a/b/run", "restart": None, "fsize": None, "signal": None,
         "run": run_all or did in RUN_DECKS, "ops": [], "keys": [], "threads": "1"}
    tables = deck_tables(text)
    present = [k for k in keys if k.rsplit(".", 1)[0] in tables]
    nops = rng.choice([1, 1, 1, 1, 1, 1, 1, 2, 2, 3])  # one change at a time reaches further
    for _ in range(nops):
        r = rng.random()
        while not runs and 0.71 <= r < 0.82 or not runs and r >= 0.93:
            r = rng.random()  # --out, --threads, a full disk, a signal: only for a run
        if r < 0.50:  # a schema key at/beyond its range, or the wrong type
            pool = present if (present and rng.random() < 0.85) else list(keys)
            key = rng.choice(pool)
            val = value_for(keys[key], key, rng)
            m["sets"].append(f"{key}={val}")
            m["keys"].append(key)
            m["ops"].append(f"set {key}")
        elif r < 0.57:  # an either/or pair, both given
            a, b = rng.choice(EITHER)
            m["sets"] += [f"{a}={EITHER_VALUES[a]}", f"{b}={EITHER_VALUES[b]}"]
            m["keys"] += [a, b]
            m["ops"].append(f"either {a}+{b}")
            m["either"] = True
        elif r < 0.64:  # raw --set strings
            s = rng.choice(["nosuch.key=1", "simulation.nosuch=1", "simulation.steps",
                            "=3", "simulation.steps=", "simulation.steps=3\nsimulation.seed=2",
                            "fluid..tau=0.7", "fluid.tau.x=1", "fluid=1", "simulation=\"x\"",
                            "flüid.tau=0.7", "fluid.tau = 0.7", " fluid.tau=0.7",
                            "x" * 5000 + "=1", "fluid.tau=0.7=0.8", "fluid.tau=\"0.7",
                            "particles.init.positions=[" + ",".join(["1e-5"] * 20001) + "]",
                            "simulation.seed=-1", "simulation.seed=18446744073709551615",
                            "output.checkpoint_file=run.json",
                            "output.checkpoint_file=\"../../escape.h5\""])
            m["sets"].append(s)
            m["ops"].append(f"raw --set {s[:40]!r}")
        elif r < 0.71:  # checkpoint file names
            p = rng.choice(PATHS)
            m["sets"].append("output.checkpoint_file=" + json.dumps(p, ensure_ascii=False))
            m["keys"].append("output.checkpoint_file")
            m["ops"].append(f"checkpoint_file {p[:40]!r}")
            if rng.random() < 0.5:
                m["sets"].append(f"output.checkpoint_steps={rng.choice([1, 2])}")
        elif r < 0.78:  # --out
            m["out"] = rng.choice(OUTS)
            m["ops"].append(f"--out {m['out'][:40]!r}")
        elif r < 0.82:  # --threads
            m["threads"] = rng.choice(["0", "-1", "1000", "65536", "x", "2.5", "", "2",
                                       "99999999999999999999"])
            m["ops"].append(f"--threads {m['threads']!r}")
        elif r < 0.86:  # --restart with an unusable file
            m["restart"] = rng.choice(["MISSING", "EMPTY", "DECK", "DIR", "/dev/null",
                                       "GARBAGE", "CANARY", "TRUNCATED_H5"])
            m["ops"].append(f"--restart {m['restart']}")
        elif r < 0.93:  # the deck's text
            text, desc, key = mutate_text(m["text"] or text, rng)
            m["text"] = text
            if key:
                m["keys"].append("*." + key)
            m["ops"].append(f"text: {desc}")
        elif r < 0.965:  # a full disk
            m["fsize"] = rng.choice([0, 1, 512, 4096, 65536, 1 << 20])
            m["ops"].append(f"file size limit {m['fsize']} B")
        else:  # a signal during the run
            m["signal"] = (rng.choice([signal.SIGINT, signal.SIGTERM]),
                           rng.choice([0.05, 0.1, 0.2, 0.4, 0.8, 1.5]))
            m["ops"].append(f"signal {signal.Signals(m['signal'][0]).name} after "
                            f"{m['signal'][1]} s")
    if rng.random() < 0.03:  # a special deck path instead of a deck
        m["special_deck"] = rng.choice(["/dev/null", "/dev/zero", "DIR", "MISSING", "EMPTY",
                                        "BINARY"])
        m["ops"].append(f"deck {m['special_deck']}")
    return m


def plain_mutant(deck, sets=(), index=0, run=True, **extra):
    """A hand-made mutant (tests of the classifier): deck path, --set strings, overrides."""
    m = {"index": index, "deck": str(deck), "deck_id": Path(deck).stem, "text": None,
         "sets": list(sets), "cli": [], "out": "o/a/b/run", "restart": None, "fsize": None,
         "signal": None, "run": run, "ops": ["hand-made"], "threads": "1",
         "keys": [s.split("=", 1)[0] for s in sets]}
    m.update(extra)
    return m


# ----------------------------------------------------------------------------------------------
# Running one mutant in its sandbox.

ASAN = {"on": False}  # set by main when the binary is built with AddressSanitizer


def is_asan(binary):
    try:
        return b"__asan_init" in Path(binary).read_bytes()
    except OSError:
        return False


def limits(mem_bytes, fsize):
    def pre():
        os.setsid()
        if mem_bytes and not ASAN["on"]:  # ASan reserves terabytes of shadow: its own limits
            resource.setrlimit(resource.RLIMIT_AS, (mem_bytes, mem_bytes))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
        if fsize is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
    return pre


def snapshot(root, skip=None):
    files = {}
    for dirpath, dirnames, filenames in os.walk(root):
        d = Path(dirpath)
        if skip is not None and (d == skip or skip in d.parents):
            dirnames[:] = []
            continue
        for f in filenames:
            p = d / f
            try:
                st = p.lstat()
                files[str(p)] = (st.st_size, st.st_mtime_ns)
            except OSError:
                pass
    return files


def prepare_sandbox(m, sandbox, lbdem):
    sandbox.mkdir(parents=True)
    (sandbox / "ABS").mkdir()
    (sandbox / "EXISTING").mkdir()
    (sandbox / "EXISTING/keep.txt").write_text("keep me\n")
    (sandbox / "CANARY").write_text("canary\n")
    (sandbox / "o/a/b").mkdir(parents=True)
    deck = Path(m["deck"])
    if m["text"] is not None:
        deck = sandbox / Path(m["deck"]).name
        deck.write_bytes(m["text"].encode("utf-8", "surrogateescape"))
    sd = m.get("special_deck")
    if sd:
        deck = {"/dev/null": Path("/dev/null"), "/dev/zero": Path("/dev/zero"),
                "DIR": sandbox / "EXISTING", "MISSING": sandbox / "missing.toml"}.get(sd)
        if sd == "EMPTY":
            deck = sandbox / "empty.toml"
            deck.write_text("")
        if sd == "BINARY":
            deck = sandbox / "binary.toml"
            deck.write_bytes(bytes(range(256)) * 64)
    return deck


def restart_path(m, sandbox, deck, work):
    r = m["restart"]
    if r is None:
        return None
    if r == "MISSING":
        return str(sandbox / "missing.h5")
    if r == "EMPTY":
        (sandbox / "empty.h5").write_bytes(b"")
        return str(sandbox / "empty.h5")
    if r == "DECK":
        return str(deck)
    if r == "DIR":
        return str(sandbox / "EXISTING")
    if r == "CANARY":
        return str(sandbox / "CANARY")
    if r == "GARBAGE":
        (sandbox / "garbage.h5").write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(range(256)) * 40)
        return str(sandbox / "garbage.h5")
    if r == "TRUNCATED_H5":
        real = work / "reference_checkpoint.h5"
        data = real.read_bytes() if real.exists() else b"\x89HDF\r\n\x1a\n"
        (sandbox / "truncated.h5").write_bytes(data[: max(8, len(data) // 2)])
        return str(sandbox / "truncated.h5")
    return r


def call_env(mem):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    if ASAN["on"] and mem:
        mb = mem // 2**20
        extra = f"hard_rss_limit_mb={mb}:max_allocation_size_mb={mb}:allocator_may_return_null=1"
        env["ASAN_OPTIONS"] = ":".join(x for x in (env.get("ASAN_OPTIONS", ""), extra) if x)
    return env


def call(args, cwd, timeout, mem, fsize=None, sig=None):
    t0 = time.monotonic()
    p = subprocess.Popen(args, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         preexec_fn=limits(mem, fsize), env=call_env(mem))
    timed_out = False
    try:
        if sig:
            try:
                out, err = p.communicate(timeout=sig[1])
            except subprocess.TimeoutExpired:
                p.send_signal(sig[0])
                out, err = p.communicate(timeout=timeout)
        else:
            out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        timed_out = True
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        out, err = p.communicate()
    return {"rc": None if timed_out else p.returncode, "timed_out": timed_out, "args": args,
            "stdout": out.decode("utf-8", "replace"), "stderr": err.decode("utf-8", "replace"),
            "wall": time.monotonic() - t0}


def names_something(msg, m, keys):
    if any(k in msg for k in m["keys"]):
        return True
    if re.search(r"--set|--out|--threads|--restart|\.toml:\d+|checkpoint|deck|"
                 r"[Nn]o such file|[Pp]ermission|output folder|memory", msg):
        return True
    return any(k in msg or k.rsplit(".", 1)[0] in msg for k in keys)  # a key or its table


ANALYSIS_CSV = {"aggregates.csv", "crossings.csv", "profiles.csv", "pressure.csv",
                "fluid_profile.csv"}


def nonfinite_outputs(out_dir):
    """NaN/Inf in series.csv, run.json and any other CSV; the analysis CSVs document nan as
    'no data yet' (docs/analysis.md: an empty bin, before analysis.start, 0/0 shares), so there
    only Inf counts."""
    bad = []
    if not out_dir or not isdir(out_dir):
        return bad
    for p in sorted(out_dir.rglob("*")):
        if not p.is_file():
            continue
        if p.suffix in (".csv", ".json"):
            try:
                text = p.read_text(errors="replace")
            except OSError:
                continue
            for ln, line in enumerate(text.splitlines(), 1):
                toks = [t.strip().strip('"') for t in re.split(r"[,:\[\]{} ]", line)]
                pat = r"[-+]?(inf|infinity)" if p.name in ANALYSIS_CSV else \
                    r"[-+]?(nan|inf|infinity)"
                if any(re.fullmatch(pat, t, re.I) for t in toks if t):
                    bad.append(f"{p.name}:{ln}: {line.strip()[:120]}")
                    break
    return bad


def damaged_run_files(out_dir):
    bad = []
    if not out_dir or not isdir(out_dir):
        return bad
    for p in out_dir.iterdir():
        if not p.is_file() or not RUN_FILES.match(p.name):
            continue
        data = p.read_bytes()
        if data.startswith(b"\x89HDF"):
            bad.append(f"{p.name} holds an HDF5 file")
            continue
        try:
            if p.suffix == ".json":
                json.loads(data)
            elif p.suffix == ".toml":
                tomllib.loads(data.decode())
            elif p.suffix in (".vti", ".vtp", ".pvd"):
                if not data.lstrip().startswith(b"<"):
                    raise ValueError("not XML")
            elif p.suffix == ".csv":
                data.decode()
        except Exception as e:  # noqa: BLE001 - any unreadable file of the run is a finding
            bad.append(f"{p.name} unreadable ({type(e).__name__})")
    return bad


def classify_call(res, m, keys, phase, out_dir, sandbox, before, deck):
    """(class, note) for one call."""
    msg = res["stderr"] + res["stdout"]
    if res["timed_out"]:
        costly = [k for k in m["keys"] if k in COST_KEYS or k.startswith("*.") and
                  any(c.endswith(k[1:]) for c in COST_KEYS)]
        if costly and not m.get("special_deck"):
            return "slow", f"timeout after {res['wall']:.0f} s (mutated {', '.join(costly)})"
        return "hung", f"timeout after {res['wall']:.0f} s"
    rc = res["rc"]
    if SANITIZER.search(res["stderr"]):
        line = next(l for l in res["stderr"].splitlines() if SANITIZER.search(l))
        return "crashed", "sanitizer: " + line.strip()[:200]
    if rc < 0 and m.get("signal") and -rc == m["signal"][0] and \
            not (out_dir and out_dir.exists() and any(out_dir.iterdir())):
        # the signal came while the process was still starting (the dynamic loader, before
        # main() installs lbdem's handler): the default action, nothing written, nothing lost
        return "stopped", f"killed by {signal.Signals(-rc).name} while starting, nothing written"
    if rc < 0:
        return "crashed", f"killed by {signal.Signals(-rc).name}"
    if rc not in (0, 1, 2, 3, 4, 5):
        return "crashed", f"exit {rc}"
    if re.search(r"\.toml:0\b", msg):
        return "lied", "location deck.toml:0 in: " + first_line(res["stderr"])
    # files that were there before the call changed or removed (wherever they are), new files
    # outside --out
    root = sandbox.parents[4]  # the mutant's folder; the call ran in its subfolder u/v/w/x/c
    after = snapshot(root)
    touched = [p for p in before if after.get(p) != before[p]]
    if touched:
        return "overwrite", "changed or removed: " + ", ".join(
            os.path.relpath(p, root) for p in sorted(touched)[:4])
    new = [p for p in after if p not in before and
           not (out_dir is not None and is_under(Path(p), out_dir))]
    if new:
        return "overwrite", "written outside --out: " + ", ".join(
            os.path.relpath(p, root) for p in sorted(new)[:4])
    if phase == "run":
        bad = damaged_run_files(out_dir)
        if any("HDF5" in b for b in bad):
            return "overwrite", "; ".join(bad[:3])
        if bad:
            return "lied", "; ".join(bad[:3])
    if rc == 0:
        if phase == "check":
            bad = [l for l in res["stdout"].splitlines() if NONFINITE.search(l)]
            if bad:
                return "silent", "check prints: " + bad[0].strip()[:160]
            if m.get("either"):
                return "lied", "both keys of an either/or pair accepted"
            return "ran", ""
        bad = nonfinite_outputs(out_dir)
        if bad:
            return "silent", "; ".join(bad[:2])
        status = run_status(out_dir)
        if status != "completed":
            return "lied", f"exit 0 but run.json status {status!r}"
        if m.get("either"):
            return "lied", "both keys of an either/or pair accepted"
        cp = checkpoint_clash(m, out_dir)
        if cp:
            return "overwrite", cp
        resolved = out_dir / "deck.resolved.toml"
        if isfile(resolved):  # the resolved deck reproduces the run
            again = call([lbdem_of(res), "check", str(resolved)], sandbox, 30, None)
            if again["rc"] != 0:
                return "lied", (f"deck.resolved.toml fails check (exit {again['rc']}): " +
                                first_line(again["stderr"]))
        return "ran", ""
    if rc in (2, 3):
        if not res["stderr"].strip() or not names_something(msg, m, keys):
            return "unclear", f"exit {rc}: " + first_line(res["stderr"])
        if phase == "run":
            status = run_status(out_dir)
            if status == "running":
                return "lied", f"exit {rc} but run.json says running"
        return "refused", ""
    if rc == 1:
        if not res["stderr"].strip() or UNCLEAR1.search(res["stderr"]):
            return "crashed", "exit 1: " + first_line(res["stderr"])
        if phase == "run" and run_status(out_dir) == "running":
            return "lied", "exit 1 but run.json says running: " + first_line(res["stderr"])
        return "error", "exit 1: " + first_line(res["stderr"])
    # 4 and 5
    status = run_status(out_dir)
    want = {4: "watchdog", 5: "interrupted"}[rc]
    if rc == 5 and not m.get("signal"):
        return "lied", "exit 5 without a signal"
    if status not in (want, None):
        return "lied", f"exit {rc} but run.json status {status!r}"
    return "stopped", f"exit {rc}"


def isdir(p):
    try:
        return p.is_dir()
    except OSError:  # a name too long, a bad byte
        return False


def isfile(p):
    try:
        return p.is_file()
    except OSError:
        return False


def lbdem_of(res):
    return res["args"][0]


def first_line(s):
    lines = [l for l in s.strip().splitlines() if l.strip()]
    return (lines[0][:200] if lines else "(no message)")


def is_under(p, d):
    try:
        p.resolve().relative_to(d.resolve())
        return True
    except (ValueError, OSError):
        return False


def run_status(out_dir):
    if not out_dir or not isfile(out_dir / "run.json"):
        return None
    try:
        return json.loads((out_dir / "run.json").read_text()).get("status")
    except (ValueError, OSError):
        return "(unreadable)"


def checkpoint_clash(m, out_dir):
    """The checkpoint written under the name of one of the run's own files."""
    names = [s.split("=", 1)[1] for s in m["sets"] if s.startswith("output.checkpoint_file=")]
    if not names or any(s.startswith("output.checkpoint_at_end=false") for s in m["sets"]):
        return ""
    try:
        name = json.loads(names[-1])
    except ValueError:
        return ""
    if not isinstance(name, str):
        return ""
    if RUN_FILES.match(Path(name).name) and isfile(out_dir / Path(name).name):
        return f"checkpoint_file {name!r} is a file of the run: one of the two is lost"
    return ""


def substitute(m, sandbox, value):
    return {"CANARY": str(sandbox / "CANARY"), "EXISTING": str(sandbox / "EXISTING"),
            "DECKDIR": str(sandbox)}.get(value, value)


def fix_abs(s, sandbox):
    # absolute checkpoint paths point into the sandbox (never elsewhere on the machine)
    return s.replace('"ABS', '"' + str(sandbox / "ABS")).replace("=ABS", "=" + str(sandbox / "ABS"))\
        .replace('"CANARY"', json.dumps(str(sandbox / "CANARY"))) \
        .replace('"DECK"', json.dumps(str(sandbox / "deck_copy.toml")))


def run_mutant(m, lbdem, work, timeout, mem, keys, keep):
    root = work / f"m{m['index']:05d}"
    shutil.rmtree(root, ignore_errors=True)
    # the calls' working folder, deep enough that --out .. with a checkpoint_file ../../../x
    # (four levels up at most) stays inside root
    sandbox = root / "u/v/w/x/c"
    deck = prepare_sandbox(m, sandbox, lbdem)
    shutil.copy(m["deck"], sandbox / "deck_copy.toml")
    sets = [fix_abs(s, sandbox) for s in m["sets"]]
    restart = restart_path(m, sandbox, deck, work)
    setargs = [a for s in sets for a in ("--set", s)]
    rsargs = ["--restart", restart] if restart else []
    phases = []
    steps_given = any(s.startswith("simulation.steps=") for s in sets)
    end_given = any(s.startswith("simulation.end_time=") for s in sets)
    runs = m["run"] and not (steps_given and not m.get("either")) and not \
        (end_given and not m.get("either"))
    # check sees the deck that run will run: the same few steps
    short = ["--set", f"simulation.steps={RUN_STEPS}"] if runs else []
    cmd = [lbdem, "check", str(deck), *setargs, *short, *rsargs]
    phases.append(("check", cmd, None))
    if runs:
        out = substitute(m, sandbox, m["out"])
        cmd = [lbdem, "run", str(deck), "--out", out, "--quiet", "--threads", m["threads"],
               *setargs, "--set", f"simulation.steps={RUN_STEPS}", *rsargs]
        out_dir = (sandbox / out) if out else None
        phases.append(("run", cmd, out_dir))
    result = {"index": m["index"], "deck": m["deck_id"], "ops": m["ops"], "phases": []}
    worst = None
    check_rc = None
    for phase, cmd, out_dir in phases:
        before = snapshot(root)
        res = call(cmd, sandbox, timeout, mem, m["fsize"] if phase == "run" else None,
                   m["signal"] if phase == "run" else None)
        cls, note = classify_call(res, m, keys, phase, out_dir, sandbox, before, deck)
        if phase == "check":
            check_rc = res["rc"]
        elif cls in ("ran", "refused") and check_rc is not None and not m.get("either"):
            cli_only = m["out"] != "o/a/b/run" or m["threads"] != "1" or m["fsize"] is not None \
                or m["signal"] is not None
            if check_rc == 0 and res["rc"] in (2, 3) and not cli_only:
                cls, note = "lied", f"check accepts, run refuses (exit {res['rc']}): " + \
                    first_line(res["stderr"])
            if check_rc in (2, 3) and res["rc"] == 0:
                cls, note = "lied", f"check refuses (exit {check_rc}), run runs"
        result["phases"].append({"phase": phase, "rc": res["rc"], "class": cls, "note": note,
                                 "wall": round(res["wall"], 2),
                                 "cmd": repro(sandbox, cmd, mem, m, phase),
                                 "stderr": res["stderr"][-1500:]})
        if worst is None or RANK[cls] > RANK[worst]:
            worst = cls
    result["class"] = worst
    if worst in OK_CLASSES and not keep:
        shutil.rmtree(root, ignore_errors=True)
    return result


def repro(sandbox, cmd, mem, m, phase):
    """A shell command line that repeats the call: its folder, limits, full disk and signal."""
    line = shlex.join(str(c) for c in cmd)
    limits_ = []
    if mem and not ASAN["on"]:
        limits_.append(f"ulimit -v {mem // 1024}")
    if phase == "run" and m["fsize"] is not None:
        limits_.append(f"trap '' XFSZ; ulimit -f {m['fsize'] // 1024}")  # bash: 1024-byte units
    if limits_:
        line = f"({'; '.join(limits_)}; exec {line})"
    if phase == "run" and m["signal"]:
        sig, delay = m["signal"]
        line += f" & sleep {delay}; kill -{signal.Signals(sig).name[3:]} $!; wait $!"
    return "cd " + shlex.quote(str(sandbox)) + " && " + line


def reference_checkpoint(lbdem, work):
    """A real checkpoint for the truncated-checkpoint mutants."""
    out = work / "reference_run"
    call([lbdem, "run", str(ROOT / "inputs/poiseuille_2d.toml"), "--out", str(out), "--quiet",
          "--threads", "1", "--set", "simulation.steps=3"], work, 60, None)
    if (out / "checkpoint.h5").exists():
        shutil.copy(out / "checkpoint.h5", work / "reference_checkpoint.h5")


def signature(note):
    """A note with the paths, numbers and quoted values blanked: one line per distinct defect."""
    s = re.sub(r"[\w.~-]*(/[^\s:'\"]+)+", "PATH", note.replace("either/or", "either-or"))
    s = re.sub(r"'[^']*'", "'…'", s)
    s = re.sub(r"[-+]?\d+(\.\d+)?(e[-+]?\d+)?", "N", s)
    return s


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lbdem", default=str(ROOT / "build/release/lbdem"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--count", type=int, default=200)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds per call")
    ap.add_argument("--mem-gib", type=float, default=4.0, help="RLIMIT_AS per call (0: none)")
    ap.add_argument("--only", default="", help="comma-separated mutant indices to replay")
    ap.add_argument("--work", default="", help="sandbox folder (default: a temporary one)")
    ap.add_argument("--keep", action="store_true", help="keep every sandbox, not only failures")
    ap.add_argument("--run-all", action="store_true", help="run a few steps of every deck")
    ap.add_argument("--fail-on", default="crashed,hung,silent,overwrite,lied")
    ap.add_argument("--json", default="", help="write every result to this file")
    ap.add_argument("--list", action="store_true", help="print the mutants, run nothing")
    a = ap.parse_args()
    lbdem = str(Path(a.lbdem).resolve())
    ASAN["on"] = is_asan(lbdem)
    keys = load_keys(lbdem)
    decks = shipped_decks()
    indices = [int(i) for i in a.only.split(",")] if a.only else list(range(a.count))
    mutants = [make_mutant(a.seed, i, decks, keys, a.run_all) for i in indices]
    if a.list:
        for m in mutants:
            print(m["index"], m["deck_id"], "run" if m["run"] else "check", "|",
                  "; ".join(m["ops"]))
        return 0
    work = Path(a.work).resolve() if a.work else Path(tempfile.mkdtemp(prefix="lbdem_fuzz_"))
    work.mkdir(parents=True, exist_ok=True)
    mem = int(a.mem_gib * 2**30) if a.mem_gib > 0 else None
    reference_checkpoint(lbdem, work)
    t0 = time.monotonic()
    results, harness_errors = [], []
    with cf.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as ex:
        futs = [ex.submit(run_mutant, m, lbdem, work, a.timeout, mem, keys, a.keep)
                for m in mutants]
        for m, f in zip(mutants, futs):
            try:
                results.append(f.result())
            except Exception:  # noqa: BLE001 - a harness bug: report it, go on, fail at the end
                import traceback
                harness_errors.append(f"#{m['index']}: " + traceback.format_exc())
    wall = time.monotonic() - t0
    counts = {c: sum(r["class"] == c for r in results) for c in ALL_CLASSES}
    print(f"lbdem fuzz: seed {a.seed}, {len(results)} mutants, {wall:.0f} s, work {work}"
          + (" (AddressSanitizer build)" if ASAN["on"] else ""))
    print("| tried | " + " | ".join(ALL_CLASSES) + " |")
    print("|---" * (len(ALL_CLASSES) + 1) + "|")
    print(f"| {len(results)} | " + " | ".join(str(counts[c]) for c in ALL_CLASSES) + " |")
    fail_on = {c.strip() for c in a.fail_on.split(",") if c.strip()}
    listed = [r for r in results if r["class"] in BAD_CLASSES or r["class"] in ("error", "slow")]
    if listed:
        print("\nmutants to look at (class: note; repro):")
    for r in sorted(listed, key=lambda r: (-RANK[r["class"]], r["index"])):
        ph = max(r["phases"], key=lambda p: RANK[p["class"]])
        mark = "FAIL" if r["class"] in fail_on else "note"
        print(f"[{mark}] #{r['index']} {r['class']} ({r['deck']}; {'; '.join(r['ops'])}): "
              f"{ph['note']}")
        print(f"    {ph['cmd']}")
        print(f"    replay: {sys.argv[0]} --seed {a.seed} --only {r['index']} --keep"
              f" --lbdem {shlex.quote(lbdem)}")
    groups = {}
    for r in results:
        if r["class"] in fail_on:
            ph = max(r["phases"], key=lambda p: RANK[p["class"]])
            groups.setdefault((r["class"], signature(ph["note"])), []).append(r["index"])
    if groups:
        print("\ndistinct findings (class, note with numbers and paths blanked: mutants):")
        for (cls, sig), idx in sorted(groups.items(), key=lambda g: (-len(g[1]), g[0])):
            print(f"  {cls:9s} x{len(idx):<4d} {sig[:150]}  (#{', #'.join(map(str, idx[:6]))}"
                  f"{', ...' if len(idx) > 6 else ''})")
    if a.json:
        Path(a.json).write_text(json.dumps({"seed": a.seed, "counts": counts, "wall_s": wall,
                                            "results": results}, indent=1))
    failed = [r for r in results if r["class"] in fail_on]
    if not failed and not a.keep and not a.work:
        shutil.rmtree(work, ignore_errors=True)
    print(f"\n{len(failed)} mutant(s) in failing classes ({', '.join(sorted(fail_on))})")
    for e in harness_errors:
        print("harness error in mutant " + e)
    return 1 if failed or harness_errors else 0


if __name__ == "__main__":
    sys.exit(main())
