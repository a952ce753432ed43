#!/usr/bin/python3
"""A stand-in for `lbdem run` used by test_convergence_tool: writes a run.json whose error is
exactly C * h^2 with h = 1/N for the varied key `geometry.n` (or h = dt for `dem.dt`), so the
observed order is 2. `--set fake.fail=1` makes it fail; `--set fake.metric=none` leaves the
*_error result out; `--set fake.status=watchdog` reports a watchdog stop."""

import argparse
import json
import sys
from pathlib import Path


def main():
    p = argparse.ArgumentParser()
    p.add_argument("command")
    p.add_argument("deck")
    p.add_argument("--set", dest="sets", action="append", default=[])
    p.add_argument("--out", required=True)
    p.add_argument("--threads", type=int, default=1)
    a = p.parse_args()
    if a.command != "run":
        print(f"fake lbdem: unknown command {a.command}", file=sys.stderr)
        return 2
    sets = dict(s.split("=", 1) for s in a.sets)
    if sets.get("fake.fail") == "1":
        print("fake lbdem: failing on purpose", file=sys.stderr)
        return 3
    results = {}
    if "geometry.n" in sets:
        n = int(sets["geometry.n"])
        h, steps, cells = 1.0 / n, 100 * n, n * n
        results["l2_error"] = 0.5 * h * h
        results["max_error"] = 1.0  # not the first *_error key: the default must skip it
    else:
        dt = float(sets["dem.dt"])
        h, steps, cells = dt, int(round(1e-6 / dt)), 0
        results["rebound_error"] = 3.0 * (dt / 1e-8) ** 2
        results["steps_per_contact"] = 1e-6 / dt
    if sets.get("fake.metric") == "none":
        results = {"foo": 1.0}
    wall = 1e-6 * steps * max(cells, 1)
    run = {
        "status": sets.get("fake.status", "completed"),
        "results": results,
        "timings": {"wall_s": wall, "steps": steps, "cell_updates": steps * cells,
                    "mlups": steps * cells / wall / 1e6 if cells else 0, "threads": a.threads},
        "derived": {"dx": {"value": h, "unit": "m", "note": "fake"}},
    }
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "run.json").write_text(json.dumps(run, indent=1))
    print(f"fake lbdem: wrote {out / 'run.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
