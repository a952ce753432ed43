#!/usr/bin/python3
"""Plot columns of a run's series.csv against time, one panel per column, to a PNG.

    tools/plot_series.py OUTDIR                       # all columns -> OUTDIR/series.png
    tools/plot_series.py OUTDIR --columns mass kinetic_energy --out ke.png
    tools/plot_series.py OUTDIR/series.csv --logy --x step
    tools/plot_series.py OUTDIR --columns mass --relative   # relative drift

OUTDIR is a run folder (with series.csv) or the CSV file itself. The x column defaults to
'time' (else the first column). Run with /usr/bin/python3 (numpy + matplotlib).
"""

import argparse
import csv
import sys
from pathlib import Path


class ToolError(Exception):
    pass


def read_series(path):
    try:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if not header:
                raise ToolError(f"{path} is empty")
            cols = {name: [] for name in header}
            for lineno, row in enumerate(reader, start=2):
                if not row:
                    continue
                if len(row) != len(header):
                    raise ToolError(f"{path}:{lineno}: {len(row)} fields, header has "
                                    f"{len(header)}")
                for name, cell in zip(header, row):
                    try:
                        cols[name].append(float(cell))
                    except ValueError:
                        raise ToolError(f"{path}:{lineno}: '{cell}' in column '{name}' is not "
                                        "a number")
    except FileNotFoundError:
        raise ToolError(f"{path} not found")
    return header, cols


def main(argv=None):
    p = argparse.ArgumentParser(description="Plot series.csv columns against time.")
    p.add_argument("outdir", help="run folder holding series.csv, or the CSV file")
    p.add_argument("--columns", nargs="+", help="columns to plot (default: all but x and step)")
    p.add_argument("--x", dest="xcol", help="x column (default: 'time', else the first)")
    p.add_argument("--out", help="PNG file (default: series.png next to the CSV)")
    p.add_argument("--logy", action="store_true", help="logarithmic y axes (|value|)")
    p.add_argument("--relative", action="store_true",
                   help="plot (y - y0)/|y0| (drift of conserved quantities such as mass)")
    p.add_argument("--title", help="figure title")
    args = p.parse_args(argv)

    src = Path(args.outdir)
    csv_path = src if src.suffix == ".csv" else src / "series.csv"
    header, cols = read_series(csv_path)
    xcol = args.xcol or ("time" if "time" in cols else header[0])
    if xcol not in cols:
        raise ToolError(f"x column '{xcol}' not in {csv_path}; columns: {', '.join(header)}")
    # default: every column but x and the step counter
    names = args.columns or [h for h in header if h not in (xcol, "step")]
    missing = [n for n in names if n not in cols]
    if missing:
        raise ToolError(f"column(s) {', '.join(missing)} not in {csv_path}; columns: "
                        f"{', '.join(header)}")
    if not names:
        raise ToolError(f"{csv_path} has no column besides '{xcol}'")
    if not cols[xcol]:
        raise ToolError(f"{csv_path} has a header but no rows")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    x = np.asarray(cols[xcol])
    fig, axes = plt.subplots(len(names), 1, sharex=True, squeeze=False,
                             figsize=(8, 1.9 * len(names) + 0.8))
    for ax, name in zip(axes[:, 0], names):
        y = np.asarray(cols[name])
        label = name
        if args.relative and y.size and np.isfinite(y[0]) and y[0] != 0:
            y = (y - y[0]) / abs(y[0])
            label = f"{name}\n(rel. to t0)"
        if args.logy:
            ax.semilogy(x, np.abs(y), lw=1.2)
        else:
            ax.plot(x, y, lw=1.2)
        ax.set_ylabel(label, fontsize=9)
        ax.grid(True, alpha=0.3)
        bad = int(np.count_nonzero(~np.isfinite(y)))
        if bad:
            ax.set_title(f"{bad} non-finite value(s)", fontsize=8, color="red", loc="right")
    axes[-1, 0].set_xlabel(xcol + (" [s]" if xcol == "time" else ""))
    fig.suptitle(args.title or str(csv_path))
    fig.tight_layout()
    out = Path(args.out) if args.out else csv_path.with_name("series.png")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    print(f"[plot_series] wrote {out} ({len(names)} column(s), {len(x)} rows)")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ToolError as e:
        print(f"plot_series.py: error: {e}", file=sys.stderr)
        sys.exit(1)
