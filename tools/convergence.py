#!/usr/bin/python3
"""Error against run time: run a deck over a series of values of one key and tabulate.

For each value v of --key K it runs

    LBDEM run DECK --set K=v [--set ...] --out DIR/run_K=v --threads N

reads DIR/run_K=v/run.json and writes

    DIR/convergence.md    Markdown table: K, cells, steps, wall s, MLUPS, error, observed order
    DIR/convergence.csv   the same numbers, full precision
    DIR/convergence.json  the same, for scripts that assemble docs/validation.md
    DIR/convergence.png   error vs wall time (log-log) and error vs K with the observed orders

Observed order between consecutive rows: p = log(e_{k-1}/e_k) / log(h_{k-1}/h_k), with
h = 1/value for --scaling inverse (resolutions: cells across, radius in cells; the default)
and h = value for --scaling direct (time steps, grid spacings).

--from-json rebuilds the table and the plot from existing run folders without running.

Examples
    tools/convergence.py inputs/poiseuille_2d.toml --key geometry.cells_across \\
        --values 8 16 32 64 --set fluid.collision=bgk --threads 2
    tools/convergence.py inputs/jkr_collision.toml --key dem.dt --values 4e-8 2e-8 1e-8 \\
        --scaling direct --x-column steps_per_contact

Run with /usr/bin/python3 (numpy + matplotlib).
"""

import argparse
import csv
import json
import math
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
# The release preset's binary; CMake may place it at the build root or under src/.
LBDEM_CANDIDATES = [REPO_ROOT / "build" / "release" / "lbdem",
                    REPO_ROOT / "build" / "release" / "src" / "lbdem"]
DEFAULT_LBDEM = next((c for c in LBDEM_CANDIDATES if c.exists()), LBDEM_CANDIDATES[0])


class ToolError(Exception):
    """A failure the user can act on: printed without a traceback, exit status 1."""


def parse_args(argv):
    p = argparse.ArgumentParser(
        description="Run a deck over values of one key; table and plot of error vs run time.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=__doc__.split("Examples", 1)[1] if "Examples" in __doc__ else None)
    p.add_argument("deck", help="the TOML deck")
    p.add_argument("--key", required=True, help="deck key to vary, e.g. geometry.cells_across")
    p.add_argument("--values", nargs="+",
                   help="values of the key, in order (required unless --from-json finds them)")
    p.add_argument("--metric",
                   help="entry of run.json 'results' used as the error "
                        "(default: the first key ending in '_error')")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="K=V",
                   help="extra override passed to every run (repeatable)")
    p.add_argument("--lbdem", default=str(DEFAULT_LBDEM),
                   help=f"lbdem binary (default: {DEFAULT_LBDEM.relative_to(REPO_ROOT)} "
                        "in the repository)")
    p.add_argument("--threads", type=int, default=1, help="OpenMP threads per run (default 1)")
    p.add_argument("--out", help="output folder (default: out/convergence/<deck>_<key>)")
    p.add_argument("--title", help="title of the table and the plot")
    p.add_argument("--scaling", choices=["inverse", "direct"], default="inverse",
                   help="h = 1/value (inverse: resolutions, default) or h = value (direct: "
                        "time steps)")
    p.add_argument("--h", dest="h_values", nargs="+", type=float,
                   help="explicit h per value (when the values are not plain numbers)")
    p.add_argument("--columns", nargs="+", default=[],
                   help="extra columns: names looked up in run.json results, derived, timings")
    p.add_argument("--x-column",
                   help="x axis of the second panel: one of --columns (e.g. steps_per_contact) "
                        "instead of the key's value")
    p.add_argument("--ref-order", type=float,
                   help="draw a reference slope of this order in the error-vs-K panel")
    p.add_argument("--timeout", type=float, default=3600,
                   help="seconds allowed per run (default 3600)")
    p.add_argument("--from-json", action="store_true",
                   help="do not run; rebuild table and plot from existing DIR/run_K=v/run.json")
    p.add_argument("--quiet", action="store_true", help="do not print the table at the end")
    return p.parse_args(argv)


def run_dir_name(key, value):
    return f"run_{key}={value}"


def default_out(deck, key):
    return Path("out") / "convergence" / f"{Path(deck).stem}_{key}"


def lbdem_command(lbdem):
    """A .py fake (tests) runs under this interpreter; anything else is executed directly."""
    path = Path(lbdem)
    if path.suffix == ".py":
        return [sys.executable, str(path)]
    if not path.exists():
        raise ToolError(f"lbdem binary not found: {path}\n"
                        f"  build it first (cmake --preset release && cmake --build --preset "
                        f"release) or pass --lbdem PATH")
    if not os.access(path, os.X_OK):
        raise ToolError(f"lbdem binary is not executable: {path}")
    return [str(path)]


def tail(path, lines=15):
    try:
        text = Path(path).read_text(errors="replace").splitlines()
    except OSError:
        return "(no log)"
    return "\n".join("    " + line for line in text[-lines:])


def run_one(args, value, out_dir):
    run_dir = out_dir / run_dir_name(args.key, value)
    log_path = out_dir / (run_dir_name(args.key, value) + ".log")
    cmd = lbdem_command(args.lbdem) + ["run", args.deck, "--set", f"{args.key}={value}"]
    for s in args.sets:
        cmd += ["--set", s]
    cmd += ["--out", str(run_dir), "--threads", str(args.threads)]
    print(f"[convergence] {args.key}={value}: {' '.join(shlex.quote(c) for c in cmd)}",
          flush=True)
    t0 = time.monotonic()
    with open(log_path, "w") as log:
        log.write("$ " + " ".join(shlex.quote(c) for c in cmd) + "\n")
        log.flush()
        try:
            proc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT,
                                  timeout=args.timeout)
        except subprocess.TimeoutExpired:
            raise ToolError(f"run {args.key}={value} exceeded --timeout {args.timeout:g} s; "
                            f"log: {log_path}")
        except OSError as e:
            raise ToolError(f"cannot start {cmd[0]}: {e}")
    elapsed = time.monotonic() - t0
    if proc.returncode != 0:
        raise ToolError(f"run {args.key}={value} failed with exit status {proc.returncode} "
                        f"after {elapsed:.1f} s; log: {log_path}\n{tail(log_path)}")
    return run_dir


def load_run(run_dir, key, value):
    path = Path(run_dir) / "run.json"
    try:
        with open(path) as f:
            data = json.load(f)
    except FileNotFoundError:
        raise ToolError(f"{key}={value}: {path} is missing (did the run write it?)")
    except json.JSONDecodeError as e:
        raise ToolError(f"{key}={value}: {path} is not valid JSON: {e}")
    status = data.get("status", "completed")
    if status != "completed":
        raise ToolError(f"{key}={value}: run status is '{status}', not 'completed' ({path})")
    return data


def pick_metric(data, wanted, where):
    results = data.get("results")
    if not isinstance(results, dict) or not results:
        raise ToolError(f"{where}: run.json has no 'results' object with validation errors")
    if wanted is None:
        candidates = [k for k in results if k.endswith("_error")]
        if not candidates:
            raise ToolError(f"{where}: no result ending in '_error' in run.json; available: "
                            f"{', '.join(results)}; choose one with --metric")
        wanted = candidates[0]
    if wanted not in results:
        raise ToolError(f"{where}: metric '{wanted}' is not in run.json results; available: "
                        f"{', '.join(results)}")
    value = results[wanted]
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        raise ToolError(f"{where}: metric '{wanted}' is not a number: {value!r}")
    return wanted, float(value)


def lookup(data, name):
    """A named number from results, derived (its 'value'), or timings; None when absent."""
    for section in ("results", "derived", "timings"):
        sec = data.get(section)
        if isinstance(sec, dict) and name in sec:
            v = sec[name]
            if isinstance(v, dict):
                v = v.get("value")
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                return float(v)
            return None
    return None


def h_of(value, scaling, explicit):
    if explicit is not None:
        return explicit
    try:
        v = float(value)
    except ValueError:
        raise ToolError(f"value '{value}' is not a number: give the sizes with --h")
    if v <= 0:
        raise ToolError(f"value '{value}' must be positive to compute an order")
    return 1.0 / v if scaling == "inverse" else v


def observed_order(e0, e1, h0, h1):
    if not (e0 > 0 and e1 > 0 and h0 > 0 and h1 > 0) or h0 == h1:
        return None
    return math.log(e0 / e1) / math.log(h0 / h1)


def collect_rows(args, out_dir, values):
    rows, metric = [], args.metric
    if args.h_values is not None and len(args.h_values) != len(values):
        raise ToolError(f"--h has {len(args.h_values)} entries for {len(values)} values")
    for i, value in enumerate(values):
        run_dir = out_dir / run_dir_name(args.key, value)
        data = load_run(run_dir, args.key, value)
        metric, err = pick_metric(data, metric, f"{args.key}={value}")
        timings = data.get("timings", {}) or {}
        steps = timings.get("steps")
        updates = timings.get("cell_updates")
        cells = updates / steps if updates and steps else None
        row = {
            "value": value,
            "h": h_of(value, args.scaling, args.h_values[i] if args.h_values else None),
            "cells": cells,
            "steps": steps,
            "wall_s": timings.get("wall_s"),
            "mlups": timings.get("mlups"),
            "threads": timings.get("threads"),
            "error": err,
            "order": None,
            "extra": {c: lookup(data, c) for c in args.columns},
        }
        if rows:
            row["order"] = observed_order(rows[-1]["error"], err, rows[-1]["h"], row["h"])
        rows.append(row)
    return metric, rows


def fmt(v, spec, missing="-"):
    if v is None:
        return missing
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return format(v, spec)


def fmt_cells(c):
    if c is None:
        return "-"
    return str(int(round(c))) if abs(c - round(c)) < 1e-9 * max(1.0, abs(c)) else f"{c:.6g}"


def write_markdown(path, args, metric, rows, command_line):
    title = args.title or f"{Path(args.deck).stem}: {metric} vs {args.key}"
    hdr = [args.key, "cells", "steps", "wall s", "MLUPS", metric, "order"] + args.columns
    lines = [f"### {title}", "",
             f"Deck `{args.deck}`, varied `{args.key}` "
             f"(h = {'1/value' if args.scaling == 'inverse' else 'value'}), "
             f"threads {rows[0]['threads'] if rows and rows[0]['threads'] else args.threads}"
             + (", overrides " + ", ".join(f"`{s}`" for s in args.sets) if args.sets else "")
             + ".", "",
             "| " + " | ".join(hdr) + " |",
             "| " + " | ".join("---:" for _ in hdr) + " |"]
    for r in rows:
        cells = [str(r["value"]), fmt_cells(r["cells"]), fmt_cells(r["steps"]),
                 fmt(r["wall_s"], ".3g"), fmt(r["mlups"] if r["cells"] else None, ".1f"), fmt(r["error"], ".3e"),
                 fmt(r["order"], ".2f")]
        cells += [fmt(r["extra"][c], ".4g") for c in args.columns]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"Generated by `{command_line}`.", ""]
    Path(path).write_text("\n".join(lines))
    return "\n".join(lines)


def write_csv(path, args, metric, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([args.key, "h", "cells", "steps", "wall_s", "mlups", "threads", metric,
                    "order"] + args.columns)
        for r in rows:
            w.writerow([r["value"], repr(r["h"]), "" if r["cells"] is None else repr(r["cells"]),
                        "" if r["steps"] is None else r["steps"],
                        "" if r["wall_s"] is None else repr(r["wall_s"]),
                        "" if r["mlups"] is None else repr(r["mlups"]),
                        "" if r["threads"] is None else r["threads"], repr(r["error"]),
                        "" if r["order"] is None else repr(r["order"])]
                       + ["" if r["extra"][c] is None else repr(r["extra"][c])
                          for c in args.columns])


def write_json(path, args, metric, rows):
    doc = {"deck": args.deck, "key": args.key, "metric": metric, "scaling": args.scaling,
           "sets": args.sets, "rows": rows}
    Path(path).write_text(json.dumps(doc, indent=2) + "\n")


def write_plot(path, args, metric, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    title = args.title or f"{Path(args.deck).stem}: {metric} vs {args.key}"
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    pos = [r for r in rows if r["error"] > 0]
    timed = [r for r in pos if r["wall_s"] and r["wall_s"] > 0]
    if timed:
        ax1.loglog([r["wall_s"] for r in timed], [r["error"] for r in timed], "o-")
        for r in timed:
            ax1.annotate(f"{args.key.split('.')[-1]}={r['value']}", (r["wall_s"], r["error"]),
                         textcoords="offset points", xytext=(5, 5), fontsize=8)
    ax1.set_xlabel("wall time [s]")
    ax1.set_ylabel(metric)
    ax1.set_title("error vs wall time")
    ax1.grid(True, which="both", alpha=0.3)

    if args.x_column:
        pos = [r for r in pos if r["extra"].get(args.x_column) not in (None, 0)]
        xs = [abs(r["extra"][args.x_column]) for r in pos]
        xlabel = args.x_column
    else:
        xs = [float(r["value"]) if _is_number(r["value"]) else 1.0 / r["h"] for r in pos]
        xlabel = args.key
    ys = [r["error"] for r in pos]
    if pos:
        ax2.loglog(xs, ys, "s-", color="C1")
        for i in range(1, len(pos)):
            if pos[i]["order"] is not None:
                xm = math.sqrt(xs[i - 1] * xs[i])
                ym = math.sqrt(ys[i - 1] * ys[i])
                ax2.annotate(f"p={pos[i]['order']:.2f}", (xm, ym), textcoords="offset points",
                             xytext=(4, 6), fontsize=9)
        if args.ref_order is not None and len(pos) >= 2:
            # reference slope through the first point: e ~ h^p
            h0 = pos[0]["h"]
            ref = [ys[0] * (r["h"] / h0) ** args.ref_order for r in pos]
            ax2.loglog(xs, ref, "k--", lw=0.8, label=f"order {args.ref_order:g}")
            ax2.legend()
    ax2.set_xlabel(xlabel)
    ax2.set_ylabel(metric)
    ax2.set_title("error vs " + xlabel.split(".")[-1])
    ax2.grid(True, which="both", alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _is_number(s):
    try:
        float(s)
        return True
    except ValueError:
        return False


def discover_values(out_dir, key):
    prefix = f"run_{key}="
    found = [p.name[len(prefix):] for p in Path(out_dir).glob(prefix + "*")
             if p.is_dir() and (p / "run.json").exists()]
    if not found:
        raise ToolError(f"--from-json: no {prefix}*/run.json under {out_dir}")
    return sorted(found, key=lambda v: (0, float(v)) if _is_number(v) else (1, v))


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    out_dir = Path(args.out) if args.out else default_out(args.deck, args.key)
    if args.x_column and args.x_column not in args.columns:
        args.columns.append(args.x_column)
    if args.threads < 1:
        raise ToolError("--threads must be at least 1")
    for s in args.sets:
        if "=" not in s:
            raise ToolError(f"--set '{s}' is not of the form key=value")
    command_line = "tools/convergence.py " + " ".join(
        shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv))
    if args.from_json:
        values = args.values or discover_values(out_dir, args.key)
    else:
        if not args.values:
            raise ToolError("--values is required (or use --from-json on existing runs)")
        if not Path(args.deck).exists():
            raise ToolError(f"deck not found: {args.deck}")
        values = args.values
        lbdem_command(args.lbdem)  # fail before the first run if the binary is missing
        out_dir.mkdir(parents=True, exist_ok=True)
        metric = args.metric
        for v in values:
            run_dir = run_one(args, v, out_dir)
            # read back at once: a missing metric or a failed status stops the series early
            data = load_run(run_dir, args.key, v)
            metric, err = pick_metric(data, metric, f"{args.key}={v}")
            wall = (data.get("timings") or {}).get("wall_s")
            print(f"[convergence] {args.key}={v}: {metric} = {err:.6g}"
                  + (f", wall {wall:.3g} s" if isinstance(wall, (int, float)) else ""),
                  flush=True)
    if len(set(values)) != len(values):
        raise ToolError("--values contains duplicates")
    metric, rows = collect_rows(args, out_dir, values)
    out_dir.mkdir(parents=True, exist_ok=True)
    table = write_markdown(out_dir / "convergence.md", args, metric, rows, command_line)
    write_csv(out_dir / "convergence.csv", args, metric, rows)
    write_json(out_dir / "convergence.json", args, metric, rows)
    write_plot(out_dir / "convergence.png", args, metric, rows)
    if not args.quiet:
        print(table)
    print(f"[convergence] wrote {out_dir}/convergence.{{md,csv,json,png}}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ToolError as e:
        print(f"convergence.py: error: {e}", file=sys.stderr)
        sys.exit(1)
    except KeyboardInterrupt:
        sys.exit(130)
