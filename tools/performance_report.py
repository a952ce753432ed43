#!/usr/bin/python3
"""Run the benchmarks and refresh the generated tables in docs/performance.md.

    /usr/bin/python3 tools/performance_report.py [--lbdem build/release/lbdem]
        [--only fluid|dem|lammps|coupled|channel|smalldem|multirate|dragupdate ...] [--repeats 3]
        [--baseline OLD_LBDEM]   (smalldem: the same bench with a binary built before a change)

Each table sits between `<!-- BEGIN name -->` and `<!-- END name -->` markers in
docs/performance.md; the prose and the notes around them are kept as they are. The raw JSON
lines go to docs/performance/<name>.jsonl. Medians over --repeats runs of the whole bench.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def bench(lbdem, what, repeats, from_raw=False):
    if from_raw:  # rebuild the table from the JSON lines of the last run
        lines = (ROOT / f"docs/performance/{what}.jsonl").read_text().splitlines()
        return [[json.loads(l)] for l in lines if l.strip()]
    runs = []
    for _ in range(repeats):
        p = subprocess.run([str(lbdem), "bench", what, "--json"], capture_output=True, text=True,
                           check=True)
        runs.append([json.loads(l) for l in p.stdout.splitlines() if l.startswith("{")])
    return runs


def median_rows(runs, keyf, fields):
    groups = defaultdict(list)
    order = []
    for run in runs:
        for r in run:
            k = keyf(r)
            if k not in groups:
                order.append(k)
            groups[k].append(r)
    out = []
    for k in order:
        rows = groups[k]
        m = dict(rows[0])
        for f in fields:
            vals = [r[f] for r in rows if isinstance(r.get(f), (int, float))]
            if vals:
                m[f] = statistics.median(vals)
        m["repeats"] = len(rows)
        out.append(m)
    return out


def fluid_table(rows):
    lines = ["| lattice | cells | real | threads | MLUPS | bandwidth GB/s | roofline MLUPS | fraction |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['lattice']} | {r['cells']} | {r.get('precision', 'double')} | "
                     f"{r['threads']} | {r['mlups']:.1f} | "
                     f"{r['bandwidth_gbs']:.1f} | {r['roofline_mlups']:.1f} | "
                     f"{r['fraction']:.2f} |")
    return "\n".join(lines)


def dem_table(rows):
    lines = ["| N | solid fraction | threads | particle-steps/s | contacts/particle |",
             "|---|---|---|---|---|"]
    for r in rows:
        cpp = f"{r['contacts'] / r['n']:.2f}" if "contacts" in r else ""
        lines.append(f"| {r['n']} | {r['fraction']} | {r['threads']} | "
                     f"{r['particle_steps_per_s']:.3g} | {cpp} |")
    return "\n".join(lines)


def coupled_table(rows):
    lines = ["| particles | cells | closure | filter passes | threads | sub-steps | "
             "s per fluid step | coupling share | fields | particle hooks | exchange |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['n']:.0f} | {r['cells']:.0f} | {r.get('drag', 'beetstra')} | "
                     f"{r.get('filter_passes', 4)} | "
                     f"{r['threads']} | {r['substeps']} | {r['wall_s_per_fluid_step']:.4f} | "
                     f"{100 * r['coupling_share']:.0f} % | {100 * r['fields_share']:.0f} % | "
                     f"{100 * r['particles_share']:.0f} % | {100 * r['exchange_share']:.0f} % |")
    return "\n".join(lines)


def full_case_text(seconds):
    """The extrapolated full case: hours from one hour up, else minutes."""
    return f"{seconds / 3600:.1f} h" if seconds >= 3600 else f"{seconds / 60:.1f} min"


def channel_table(rows):
    lines = ["| scene | particles | threads | DEM team | µs per DEM step | sim s per wall s | "
             "full case | fluid | neighbours | contacts | drag + coupling | integration | "
             "analysis | output |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        full_s = full_case_text(r["full_case_wall_s"])
        pct = lambda k: f"{100 * r[k]:.0f} %"
        lines.append(f"| {r['scene']} | {r['n']} | {r['threads']} | {r.get('dem_team', '')} | "
                     f"{r['us_per_dem_step']:.1f} | {r['sim_s_per_wall_s']:.3g} | {full_s} | "
                     f"{pct('fluid_share')} | {pct('neighbors_share')} | "
                     f"{pct('contacts_share')} | {pct('coupling_share')} | "
                     f"{pct('integration_share')} | {pct('analysis_share')} | "
                     f"{pct('output_share')} |")
    return "\n".join(lines)


def speedup_table(rows, head, label, group, is_base, cols):
    """Bench-channel variants: a label column, then `group`, µs per DEM step, full case and the
    speed-up over the row of the same group that `is_base` picks, then the shares in `cols`."""
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    base = {r[group]: r["us_per_dem_step"] for r in rows if is_base(r)}
    for r in rows:
        pct = lambda k: f"{100 * r.get(k, 0):.0f} %"
        sp = base.get(r[group], 0) / r["us_per_dem_step"] if r["us_per_dem_step"] else 0
        lines.append(f"| {label(r)} | {r['us_per_dem_step']:.1f} | "
                     f"{full_case_text(r['full_case_wall_s'])} | {sp:.2f} | "
                     + " | ".join(pct(k) for k in cols) + " |")
    return "\n".join(lines)


def multirate_table(rows):
    return speedup_table(
        rows, "| build | scene | particles | µs per DEM step | full case | speed-up | free flights | "
        "contacts | integration | drag + coupling |",
        lambda r: f"{r['build']} | {r['scene']} | {r['n']}", "scene",
        lambda r: r["build"] == rows[0]["build"],
        ["multirate_free_fraction", "contacts_share", "integration_share", "coupling_share"])


def dragupdate_table(rows):
    return speedup_table(
        rows, "| coupling.drag_update | threads | µs per DEM step | full case | speed-up | "
        "free flights | fluid | contacts | drag + coupling | integration |",
        lambda r: f"`{r['update']}` | {r['threads']}", "threads",
        lambda r: r["update"] == "sub_step",
        ["multirate_free_fraction", "fluid_share", "contacts_share", "coupling_share",
         "integration_share"])


def smalldem_table(rows):
    lines = ["| build | N | threads | DEM team | particle-steps/s | µs per step | "
             "speed-up 2 vs 1 thread |", "|---|---|---|---|---|---|---|"]
    one = {(r["build"], r["n"]): r["particle_steps_per_s"] for r in rows if r["threads"] == 1}
    for r in rows:
        base = one.get((r["build"], r["n"]))
        sp = f"{r['particle_steps_per_s'] / base:.2f}" if base and r["threads"] != 1 else ""
        lines.append(f"| {r['build']} | {r['n']} | {r['threads']} | {r.get('dem_team', '')} | "
                     f"{r['particle_steps_per_s']:.3g} | "
                     f"{1e6 * r['n'] / r['particle_steps_per_s']:.1f} | {sp} |")
    return "\n".join(lines)


def load_average():
    try:
        return float(Path("/proc/loadavg").read_text().split()[0])
    except OSError:
        return float("nan")


def bench_env(lbdem, what, repeats, env_list):
    """bench `what` once per environment override in env_list, repeats times each."""
    runs = []
    for _ in range(repeats):
        run = []
        for env in env_list:
            e = dict(os.environ, **env)
            p = subprocess.run([str(lbdem), "bench", what, "--json"], capture_output=True,
                               text=True, check=True, env=e)
            run += [json.loads(l) for l in p.stdout.splitlines() if l.startswith("{")]
        runs.append(run)
    return runs


def channel_variants(variants, common, tag, repeats, scene=None):
    """`lbdem bench channel --json` once per (label, binary, extra args) variant, alternating
    within each repeat; each row tagged row[tag] = label (only `scene`'s rows when given)."""
    runs = []
    for _ in range(repeats):
        run = []
        for label, exe, extra in variants:
            p = subprocess.run([str(exe), "bench", "channel", "--json", *common, *extra],
                               capture_output=True, text=True, check=True)
            for l in p.stdout.splitlines():
                if l.startswith("{"):
                    r = json.loads(l)
                    if scene is None or r["scene"] == scene:
                        r[tag] = label
                        run.append(r)
        runs.append(run)
    return runs


def save_runs(raw, name, runs, loads=None):
    """Tag every row with the load averages (when measured now) and keep the raw JSON lines."""
    if loads is not None:
        for run in runs:
            for r in run:
                r["load_average"] = loads
    (raw / f"{name}.jsonl").write_text("\n".join(json.dumps(r) for run in runs for r in run)
                                       + "\n")


def load_note(runs):
    la = runs[0][0].get("load_average") if runs and runs[0] else None
    return f" (1-minute load average {la[0]:.1f} before, {la[1]:.1f} after)" if la else ""


def replace_block(text, name, body):
    pat = re.compile(rf"(<!-- BEGIN {name} -->\n).*?(<!-- END {name} -->)", re.S)
    if not pat.search(text):
        raise SystemExit(f"the page has no block {name} (<!-- BEGIN {name} --> … END)")
    return pat.sub(lambda m: m.group(1) + body + "\n" + m.group(2), text)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--lbdem", default=str(ROOT / "build/release/lbdem"))
    ap.add_argument("--only", nargs="*", default=["fluid", "dem", "lammps", "coupled", "channel"])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--baseline", help="smalldem: an lbdem built before the change, run in turn "
                                       "with --lbdem (alternating, same machine state)")
    ap.add_argument("--from-raw", action="store_true",
                    help="rebuild every table from the last runs in docs/performance/ "
                    "(*.jsonl, lammps.txt), no run")
    args = ap.parse_args()
    doc = ROOT / "docs/performance.md"
    text = doc.read_text()
    raw = ROOT / "docs/performance"
    raw.mkdir(exist_ok=True)
    if "fluid" in args.only:
        runs = bench(args.lbdem, "fluid", args.repeats, args.from_raw)
        (raw / "fluid.jsonl").write_text("\n".join(json.dumps(r) for run in runs for r in run) + "\n")
        rows = median_rows(runs, lambda r: (r["lattice"], r["cells"], r.get("precision"), r["threads"]),
                           ["mlups", "bandwidth_gbs", "roofline_mlups", "fraction"])
        text = replace_block(text, "fluid-bench",
                             f"`lbdem bench fluid --json`, median of {args.repeats} runs:\n\n"
                             + fluid_table(rows))
    if "dem" in args.only:
        runs = bench(args.lbdem, "dem", args.repeats, args.from_raw)
        (raw / "dem.jsonl").write_text("\n".join(json.dumps(r) for run in runs for r in run) + "\n")
        rows = median_rows(runs, lambda r: (r["n"], r["fraction"], r["threads"]),
                           ["particle_steps_per_s", "contacts"])
        text = replace_block(text, "dem-bench",
                             f"`lbdem bench dem --json`, median of {args.repeats} runs:\n\n"
                             + dem_table(rows))
    if "coupled" in args.only:
        if args.from_raw:
            runs = bench(args.lbdem, "coupled", args.repeats, True)
        else:
            runs = bench_env(args.lbdem, "coupled", args.repeats,
                             [{"LBDEM_BENCH_COUPLED_PASSES": p, "LBDEM_BENCH_COUPLED_DRAG": d}
                              for d in ("beetstra", "stokes") for p in ("0", "4")])
        (raw / "coupled.jsonl").write_text("\n".join(json.dumps(r) for run in runs for r in run)
                                           + "\n")
        rows = median_rows(runs, lambda r: (r.get("drag", "beetstra"), r.get("filter_passes", 4),
                                            r["threads"]),
                           ["wall_s_per_fluid_step", "coupling_share", "fields_share",
                            "particles_share", "exchange_share"])
        text = replace_block(text, "coupled-bench",
                             f"`lbdem bench coupled --json` (closure and filter passes through "
                             f"LBDEM_BENCH_COUPLED_DRAG and _PASSES), median of {args.repeats} "
                             f"runs:\n\n"
                             + coupled_table(rows))
    if "channel" in args.only:
        # The DEM team: "one" is what the DEM did below 4096 particles before the one-team step
        # (one thread at any thread count), "all" the full team on every step, "adaptive" the
        # default (the faster of the two, measured during the run).
        if args.from_raw:
            runs = bench(args.lbdem, "channel", args.repeats, True)
        else:
            loads = [load_average()]
            # adaptive at 1 and 2 threads; the pinned teams only at 2 (at 1 they are the same)
            configs = [({}, ["1", "2"]), ({"LBDEM_DEM_TEAM": "all"}, ["2"]),
                       ({"LBDEM_DEM_TEAM": "one"}, ["2"])]
            runs = []
            for _ in range(args.repeats):
                run = []
                for env, threads in configs:
                    p = subprocess.run([str(args.lbdem), "bench", "channel", "--json",
                                        "--threads", *threads], capture_output=True, text=True,
                                       check=True, env=dict(os.environ, **env))
                    run += [json.loads(l) for l in p.stdout.splitlines() if l.startswith("{")]
                runs.append(run)
            loads.append(load_average())
        save_runs(raw, "channel", runs, None if args.from_raw else loads)
        rows = median_rows(runs, lambda r: (r["scene"], r.get("dem_team", ""), r["threads"]),
                           ["us_per_dem_step", "sim_s_per_wall_s", "full_case_wall_s",
                            "fluid_share", "neighbors_share", "contacts_share", "coupling_share",
                            "integration_share", "analysis_share", "output_share"])
        load = load_note(runs)
        text = replace_block(text, "channel-bench",
                             f"`lbdem bench channel --json` with LBDEM_DEM_TEAM = one, all, "
                             f"unset (adaptive), median of {args.repeats} runs{load}:\n\n"
                             + channel_table(rows))
    if "multirate" in args.only:
        # Multi-rate sub-steps against the single-rate step (same binary, the deck switch) and,
        # with --baseline, the binary of the commit before them; one thread, alternating.
        if args.from_raw:
            runs = bench(args.lbdem, "multirate", args.repeats, True)
        else:
            builds = [("after, single-rate", args.lbdem, ["--set",
                                                          "particles.time_step.multirate=false"]),
                      ("after, multi-rate", args.lbdem, [])]
            if args.baseline:
                builds.insert(0, ("before", args.baseline, []))
            loads = [load_average()]
            runs = channel_variants(builds, ["--threads", "1"], "build", args.repeats)
            loads.append(load_average())
        save_runs(raw, "multirate", runs, None if args.from_raw else loads)
        rows = median_rows(runs, lambda r: (r["build"], r["scene"]),
                           ["us_per_dem_step", "full_case_wall_s", "contacts_share",
                            "integration_share", "coupling_share", "multirate_free_fraction"])
        load = load_note(runs)
        text = replace_block(text, "multirate-bench",
                             "`lbdem bench channel --json --threads 1` [`--set "
                             "particles.time_step.multirate=false`], builds alternating, median "
                             f"of {args.repeats} runs{load}:\n\n" + multirate_table(rows))
    if "dragupdate" in args.only:
        # The 3D pipe with K_p per sub-step (default) and held per fluid step (multi-rate
        # windows open): same binary, the deck switch, alternating; pipe3d rows only.
        if args.from_raw:
            runs = bench(args.lbdem, "dragupdate", args.repeats, True)
        else:
            variants = [(u, args.lbdem, ["--set", f"coupling.drag_update={u}"])
                        for u in ("sub_step", "fluid_step")]
            loads = [load_average()]
            runs = channel_variants(variants, ["--threads", "1", "2"], "update", args.repeats,
                                    scene="pipe3d")
            loads.append(load_average())
        save_runs(raw, "dragupdate", runs, None if args.from_raw else loads)
        rows = median_rows(runs, lambda r: (r["update"], r["threads"]),
                           ["us_per_dem_step", "full_case_wall_s", "fluid_share",
                            "contacts_share", "coupling_share", "integration_share",
                            "multirate_free_fraction"])
        load = load_note(runs)
        text = replace_block(text, "dragupdate-bench",
                             "`lbdem bench channel --json --threads 1 2 --set "
                             "coupling.drag_update=…`, pipe3d, alternating, median of "
                             f"{args.repeats} runs{load}:\n\n" + dragupdate_table(rows))
    if "smalldem" in args.only:
        env = {"LBDEM_BENCH_DEM_SIZES": "8,9", "LBDEM_BENCH_DEM_FRACTIONS": "0.3",
               "LBDEM_BENCH_DEM_STEPS": "2000"}
        if args.from_raw:
            runs = bench(args.lbdem, "smalldem", args.repeats, True)
        else:
            builds = [("after", args.lbdem, {"LBDEM_DEM_TEAM": "all"}),
                      ("after, adaptive", args.lbdem, {})]
            if args.baseline:
                builds.insert(0, ("before", args.baseline, {}))
            loads = [load_average()]
            runs = []
            for _ in range(args.repeats):  # alternate the builds within each repeat
                run = []
                for name, exe, extra in builds:
                    e = dict(os.environ, **env, **extra)
                    p = subprocess.run([str(exe), "bench", "dem", "--json"], capture_output=True,
                                       text=True, check=True, env=e)
                    for l in p.stdout.splitlines():
                        if l.startswith("{"):
                            r = json.loads(l)
                            r["build"] = name
                            r["dem_team"] = extra.get("LBDEM_DEM_TEAM", "adaptive") \
                                if name != "before" else "one below 4096"
                            run.append(r)
                runs.append(run)
            loads.append(load_average())
        save_runs(raw, "smalldem", runs, None if args.from_raw else loads)
        rows = median_rows(runs, lambda r: (r["build"], r["n"], r["threads"]),
                           ["particle_steps_per_s"])
        load = load_note(runs)
        text = replace_block(text, "smalldem-bench",
                             "`LBDEM_BENCH_DEM_SIZES=8,9 LBDEM_BENCH_DEM_FRACTIONS=0.3 "
                             "LBDEM_BENCH_DEM_STEPS=2000 lbdem bench dem --json`, builds "
                             f"alternating, median of {args.repeats} runs{load}:\n\n"
                             + smalldem_table(rows))
    if "lammps" in args.only:
        if args.from_raw:  # the last run's output, as written
            out = (raw / "lammps.txt").read_text()
        else:
            p = subprocess.run(["bash", str(ROOT / "tools/bench_vs_lammps.sh")],
                               capture_output=True, text=True)
            (raw / "lammps.txt").write_text(p.stdout + p.stderr)
            out = p.stdout
        lines = [l for l in out.splitlines() if l.startswith("ratio") or l.startswith("|")]
        text = replace_block(text, "lammps",
                             "`tools/bench_vs_lammps.sh` (same command, one after the other):\n\n```\n"
                             + "\n".join(lines) + "\n```")
    doc.write_text(text)
    print(f"updated {doc}")


if __name__ == "__main__":
    main()
