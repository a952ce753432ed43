#!/usr/bin/python3
"""Run the seed paper's cases and write docs/paper-comparison.md: our figures beside each of
the paper's findings, one by one, and the stiffness-against-cost table.

    /usr/bin/python3 tools/paper_report.py [--lbdem build/release/lbdem] [--threads 2]
        [--only 2d_A4,3d_D1,...] [--full 2d_A4,2d_C4] [--full-quick 2d_A4,2d_C4]
        [--stiffness] [--stiffness-t2d 15] [--stiffness-moduli 6.5e6,6.5e5,6.5e4,1e9]
        [--reuse] [--report-only] [--out-dir out/paper] [--docs-dir docs]
    /usr/bin/python3 tools/paper_report.py --seeds 5 --jobs 2 --threads 1 [--full CASES]

- the quick matrix: every deck of inputs/paper/quick/ (or --only), plus one non-adhesive
  reference run per scene family (same deck, surface energy 0) for N̄_tot = N_tot/N_tot,ref,
  the steady references of the one-way families (steady_ref/: γ = 0, no freeze wall, to
  t_2D = 90 or t_3D = 70, past the flux balance's filling time), (finding 4 like for like)
  the 2D A decks over the 3D quick window with crossing events (quick_f4/; the 3D A runs
  record theirs), and (finding 5 like for like) 3D A.4 with the two-way deck's adhesive wall
  and D.1 with the one-way deck's freeze wall (quick_walls/);
- --full NAMES: the full decks of inputs/paper/ (paper stiffness, full length);
- --full-quick NAMES: the quick decks run for the paper's full physical time (what the issue
  asks for where a full case does not fit in a session);
- --stiffness: 2D A.4 at the paper's λ, λ/10, λ/100 and E* = 1 GPa (or --stiffness-moduli),
  the same physical time t_2D = --stiffness-t2d for each, crossings counted from a third of it;
- --seeds N [--full CASES] [--seeds-t2d T] [--jobs J]: seed ensembles. Each case (default
  2d_A1,2d_A4,2d_C1,2d_C4; the full decks: the paper's stiffness) runs for seeds 1..N, to the
  full length or to t_2D = T, with one non-adhesive reference per family and seed (γ = 0, no
  freeze wall, to t_2D = 90: past the filling time of the flux balance), J runs at a time; the
  2D findings 1–3 are judged from 95 % intervals over the seeds (tools/seed_stats.py) and
  written to docs/paper-seeds.md with their figures (runs under out/paper/seeds/; each
  completed run is archived first in docs/paper/seed_runs/, and the page is made from that
  archive: commit it, and a later session on another machine adds its seeds to the same page);
  --full CASE:K,... and ref:<family>:K give that case or reference K seeds instead of N (e.g.
  --seeds 5 --full 2d_A1:3,2d_A4,2d_C1:1,2d_C4,ref:2d_A:2,ref:2d_C:1);
- --reuse: keep runs whose run.json says "completed" (in out/, or archived: a machine without
  out/ runs only what the archive lacks) and continue interrupted ones from their
  checkpoints (in their own folders);  --report-only: run nothing;
- --out-dir, --docs-dir: where the runs are and where the page and its figures go (the unit
  test tests/unit/io/test_paper_report.py points them at a synthetic run tree).

Column names come from tools/csv_columns.json (tools/csv_columns.py), the definition that
test_csv_columns checks against the headers lbdem writes. Every figure is checked before it is
saved (check_figure): each axes must hold data that is finite, and each case the figure shows
must be named (axes title or legend); an empty plot raises EmptyFigureError instead of reaching
docs/.

Runs go to out/paper/<set>/<name>/ (series.csv, aggregates.csv, crossings.csv, profiles.csv,
pressure.csv, fluid_profile.csv, run.json). Figures are written beside the CSVs and copied to
docs/paper/; docs/paper-comparison.md is generated (nothing in it is typed by hand: the text
lives here, the numbers come from the runs).
"""
import argparse
import csv
import gzip
import io
import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.collections  # noqa: E402
import matplotlib.lines  # noqa: E402
import matplotlib.patches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import csv_columns as cc  # noqa: E402
import seed_stats as ss  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "out" / "paper"
DOCS = ROOT / "docs"
FIG = DOCS / "paper"
H, TWO_R = 0.25e-3, 0.25e-3
U = {"A": 2.9167e-3, "B": 3.8889e-3, "C": 5.8333e-3, "D1": 2.9167e-3, "D2": 5.8333e-3}
RE = {"A": 0.75, "B": 1.0, "C": 1.5, "D1": 0.75, "D2": 1.5}
PHI = {"1": 15, "2": 150, "3": 1500, "4": 15000}

# Every column this tool reads, checked against tools/csv_columns.json at import: a name lbdem
# does not write raises KeyError here instead of leaving a figure empty.
S_TIME = cc.name("series.csv", "time")
S_N = cc.name("series.csv", "particles_n")
S_FROZEN = cc.name("series.csv", "particles_frozen")
S_WALL = cc.name("series.csv", "particles_wall_contacts")
S_DELAYS = cc.name("series.csv", "particles_inject_delays")
S_NTOT = cc.name("series.csv", "analysis_n_tot")
A_TIME = cc.name("aggregates.csv", "time")
A_NTOT = cc.name("aggregates.csv", "n_tot")
A_WALL = cc.name("aggregates.csv", "wall_particles")
C_PLANE = cc.name("crossings.csv", "x_over_W")
C_SIZE = cc.name("crossings.csv", "size")
C_COUNT = cc.name("crossings.csv", "count")
P_Y = cc.name("profiles.csv", "y_over_W")
P_R = cc.name("profiles.csv", "r_over_R")
P_VP = cc.name("profiles.csv", "particle_vx_over_U")
P_UF = cc.name("profiles.csv", "fluid_ux_over_U")
DP_TIME = cc.name("pressure.csv", "time")
DP_RATIO = cc.name("pressure.csv", "dp_over_dp0")
E_TIME = cc.name("crossing_events.csv", "time")
E_PLANE = cc.name("crossing_events.csv", "x_over_W")
E_SIZE = cc.name("crossing_events.csv", "size")
E_DIR = cc.name("crossing_events.csv", "direction")
E_XI = cc.name("crossing_events.csv", "xi")
F_TIME = cc.name("fluid_profile.csv", "time")
F_Y = cc.name("fluid_profile.csv", "y_over_W")
F_U = cc.name("fluid_profile.csv", "ux_over_U")


def case_label(stem):
    """2d_A4 -> "2D A.4", 3d_D1 -> "3D D.1": the paper's case names, as legends show them."""
    dim, case = stem.split("_")
    return f"{dim.upper()} {case[0]}.{case[1:]}"


def phi(stem):
    """φ of a case: A–C from the last digit (Table 2); D.1 and D.2 are at φ = 15000."""
    case = stem.split("_")[1]
    return 15000 if case.startswith("D") else PHI[case[-1]]


# ----------------------------------------------------------------------------- runs
def stems():
    return sorted(p.stem for p in (ROOT / "inputs/paper/quick").glob("*.toml"))


def family(stem):
    """2d_A, 2d_B, 2d_C, 3d_A, 3d_D1, 3d_D2: the scenes that share a non-adhesive reference."""
    dim, case = stem.split("_")
    return f"{dim}_{case}" if case.startswith("D") else f"{dim}_{case[0]}"


def letter(stem):
    case = stem.split("_")[1]
    return case if case.startswith("D") else case[0]


def run_status(folder):
    """The status of the run in `folder` (its run.json's "status"); None without a readable
    run.json."""
    try:
        return json.loads((folder / "run.json").read_text()).get("status")
    except (OSError, json.JSONDecodeError):
        return None


def run_case(lbdem, deck, out, sets, threads, reuse):
    """Run one case into `out`. With reuse, a completed run is kept and an interrupted one
    (stopped by a signal, a time limit or the end of a session: run.json "interrupted" with its
    checkpoint) goes on from its checkpoint in its own folder, so a long campaign can span
    sessions; anything else runs from the start."""
    restart = None
    if reuse:
        status = run_status(out)
        if status == "completed":
            return
        if status == "interrupted" and (out / "checkpoint.h5").exists():
            restart = out / "checkpoint.h5"
    out.mkdir(parents=True, exist_ok=True)
    cmd = [str(lbdem), "run", str(deck), "--out", str(out), "--threads", str(threads), "--quiet"]
    if restart is not None:
        cmd += ["--restart", str(restart)]
    for s in sets:
        cmd += ["--set", s]
    print("run:", " ".join(cmd[2:]), flush=True)
    p = subprocess.run(cmd, capture_output=True, text=True)
    # a continuation adds to the first part's log
    with open(out / "stdout.txt", "a" if restart is not None else "w") as f:
        f.write(p.stdout + p.stderr)
    if p.returncode != 0:
        print(f"  exit {p.returncode}: {(p.stdout + p.stderr)[-1500:]}", flush=True)


NO_ADHESION = ["particles.surface_energy=0", "particles.walls.surface_energy=0"]
# The seed ensembles' reference is the channel without adhesion at all: the freeze wall stands
# for adhesion to the wall (a particle that touches it stays), so it is off too, and the count
# can reach the steady state the flux balance predicts (with the freeze wall the reference
# keeps collecting frozen particles and has none).
NO_ADHESION_NO_FREEZE = NO_ADHESION + ["particles.walls.freeze=false"]


def not_archived(runs, src_root, arch_root):
    """The runs of `runs` (deck, out, sets) whose folder under `src_root` has no completed copy
    in the archive `arch_root`: on a machine without out/, the archive is what was run."""
    return [r for r in runs
            if run_status(arch_root / r[1].relative_to(src_root)) != "completed"]


def run_many(lbdem, jobs, threads, reuse, runs):
    """run_case for every (deck, out, sets) of `runs`, `jobs` at a time (each `threads`
    threads); the list is run in its order, so put the longest first."""
    import concurrent.futures as cf
    with cf.ThreadPoolExecutor(max(1, jobs)) as ex:
        list(ex.map(lambda r: run_case(lbdem, r[0], r[1], r[2], threads, reuse), runs))


# ----------------------------------------------------------------------------- reading
def csv_rows(path):
    """The rows of a CSV table without its comment lines, read from PATH or, failing that, from
    its gzipped copy PATH.gz (the run archive's form); None if neither exists."""
    gz = path.with_name(path.name + ".gz")
    if not path.exists() and not gz.exists():
        return None
    with (open(path) if path.exists() else gzip.open(gz, "rt")) as f:
        return list(csv.reader(row for row in f if not row.startswith("#")))


def read_csv(path):
    """The columns of a CSV table (numbers as arrays); {} if there is none (csv_rows)."""
    rows = csv_rows(path)
    if not rows:
        return {}
    head = rows[0]
    cols = {h: [] for h in head}
    for r in rows[1:]:
        for h, v in zip(head, r):
            try:
                cols[h].append(float(v))
            except ValueError:
                cols[h].append(v)
    return {h: (np.array(v) if v and not isinstance(v[0], str) else v) for h, v in cols.items()}


def col(d, *names):
    for n in names:
        if n in d:
            return d[n]
    return None


class Run:
    def __init__(self, out, stem):
        self.out, self.stem = out, stem
        self.ok = (out / "run.json").exists()
        self.json = json.loads((out / "run.json").read_text()) if self.ok else {}
        self.status = self.json.get("status", "missing")
        self.wall = self.json.get("timings", {}).get("wall_s", math.nan)
        self.series = read_csv(out / "series.csv")
        self.agg = read_csv(out / "aggregates.csv")
        self.cross = read_csv(out / "crossings.csv")
        self.prof = read_csv(out / "profiles.csv")
        self.pres = read_csv(out / "pressure.csv")
        self.fprof = read_csv(out / "fluid_profile.csv")
        self.events = read_csv(out / "crossing_events.csv")
        res = self.json.get("results", {})
        self.results = res
        self.dim = 3 if stem.startswith("3d") else 2
        self.W = H if self.dim == 2 else TWO_R
        self.U = U[letter(stem)]

    def t_end_dimless(self):
        t = col(self.series, S_TIME)
        return float(self.t_dimless(t[-1])) if t is not None and len(t) else math.nan

    def t_dimless(self, t):
        return np.asarray(t) * self.U / self.W

    def ntot(self):
        t = col(self.agg, A_TIME)
        n = col(self.agg, A_NTOT)
        if t is None or n is None:
            t, n = col(self.series, S_TIME), col(self.series, S_NTOT, S_N)
        return (np.asarray(t), np.asarray(n)) if t is not None else (np.array([]), np.array([]))

    def mean_ntot(self, t0_dimless):
        t, n = self.ntot()
        if len(t) == 0:
            return math.nan
        m = self.t_dimless(t) >= t0_dimless
        return float(np.mean(n[m])) if m.any() else math.nan

    def frozen_end(self):
        f = col(self.series, S_FROZEN)
        return float(f[-1]) if f is not None and len(f) else math.nan

    def wall_particles_end(self):
        w = col(self.agg, A_WALL)
        return float(w[-1]) if w is not None and len(w) else self.frozen_end()

    def first_deposit_time(self):
        t = col(self.series, S_TIME)
        f = col(self.series, S_FROZEN)
        w = col(self.series, S_WALL)
        for arr in (f, w):
            if arr is not None and t is not None and (arr > 0).any():
                return float(self.t_dimless(t[np.argmax(arr > 0)]))
        return math.nan

    def crossing_table(self):
        """{plane: (sizes, percent, counts)} from crossings.csv."""
        c = self.cross
        plane, size, cnt = col(c, C_PLANE), col(c, C_SIZE), col(c, C_COUNT)
        if plane is None or size is None or cnt is None:
            return {}
        out = {}
        for p in sorted(set(plane.tolist())):
            m = plane == p
            s, n = size[m], cnt[m]
            tot = n.sum()
            out[p] = (s, 100 * n / tot if tot > 0 else n * 0, n)
        return out

    def mean_crossing_size(self, plane_index=-1):
        """Aggregate-number-weighted mean size (classes ≥ 20 counted as 20) at a plane."""
        t = self.crossing_table()
        if not t:
            return math.nan
        p = sorted(t)[plane_index]
        s, _, n = t[p]
        return float((s * n).sum() / n.sum()) if n.sum() > 0 else math.nan

    def large_fraction(self, plane_index=-1, threshold=2):
        t = self.crossing_table()
        if not t:
            return math.nan
        p = sorted(t)[plane_index]
        s, _, n = t[p]
        return float(n[s >= threshold].sum() / n.sum()) if n.sum() > 0 else math.nan


# ----------------------------------------------------------------------------- figures
class EmptyFigureError(RuntimeError):
    """A figure with an axes without finite data, or a case it does not name."""


REFERENCE = "reference"  # gid of guide lines (N̄ = 1, the analytic profile): not data
BAND = "band"  # gid of an interval drawn around a curve: checked through that curve
SAVED = []  # what every saved figure held (check_figure's summary), for the unit test


def _has_finite_data(artist):
    if artist.get_gid() in (REFERENCE, BAND):
        return False
    if isinstance(artist, matplotlib.lines.Line2D):
        x = np.asarray(artist.get_xdata(), float)
        y = np.asarray(artist.get_ydata(), float)
        return bool(x.size and (np.isfinite(x) & np.isfinite(y)).any())
    if isinstance(artist, matplotlib.patches.Rectangle):
        h = artist.get_height()
        return bool(np.isfinite(h) and h != 0 and np.isfinite(artist.get_x()))
    if isinstance(artist, matplotlib.collections.Collection):
        off = np.asarray(artist.get_offsets(), float).reshape(-1, 2)
        return bool(off.size and np.isfinite(off).all(axis=1).any())
    return False


def _names_case(text, cases):
    return [c for c in cases if case_label(c) in text]


def check_figure(fig, name, cases):
    """Raise EmptyFigureError unless every axes of fig holds finite data (a line, bar or
    scatter that is not a reference guide), every data artist is named by a case, through the
    axes title or its label shown in that axes' legend, and every case of `cases` is named
    somewhere. Returns a summary (per axes: title, legend texts, data artists)."""
    summary = {"name": name, "cases": list(cases), "axes": []}
    named = set()
    for k, ax in enumerate(fig.axes):
        title = ax.get_title()
        data = [a for a in list(ax.lines) + list(ax.patches) + list(ax.collections)
                if _has_finite_data(a)]
        leg = ax.get_legend()
        legend = [t.get_text() for t in leg.get_texts()] if leg else []
        where = f"{name}, axes {k} ('{title}')"
        if not data:
            raise EmptyFigureError(f"{where}: no finite data (a column name that lbdem does not "
                                   "write, a run without that table, or a missing reference)")
        in_title = _names_case(title, cases)
        named.update(in_title)
        if not in_title:
            for a in data:
                lab = a.get_label()
                if lab.startswith("_") or not _names_case(lab, cases):
                    raise EmptyFigureError(f"{where}: a curve labelled '{lab}' names no case "
                                           f"of {[case_label(c) for c in cases]}")
                if lab not in legend:
                    raise EmptyFigureError(f"{where}: '{lab}' is not in the axes' legend")
                named.update(_names_case(lab, cases))
        summary["axes"].append({"title": title, "legend": legend, "data": len(data)})
    missing = [c for c in cases if c not in named]
    if missing:
        raise EmptyFigureError(f"{name}: case(s) {[case_label(c) for c in missing]} shown "
                               "nowhere (no data, or neither a title nor a legend names them)")
    return summary


def savefig(fig, name, runs_dir, cases):
    try:
        SAVED.append(check_figure(fig, name, cases))
    except EmptyFigureError:
        plt.close(fig)
        raise
    FIG.mkdir(parents=True, exist_ok=True)
    runs_dir.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(runs_dir / name, dpi=110)
    fig.savefig(FIG / name, dpi=110)
    plt.close(fig)
    return f"paper/{name}"


def present(runs, names):
    return [s for s in names if s in runs]


def fig_aggregates(runs, names, title, fname, base):
    names = present(runs, names)
    if not names:
        return None
    n = len(names)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.0), sharey=True, squeeze=False)
    for ax, stem in zip(axes[0], names):
        r = runs[stem]
        ax.set_title(case_label(stem) + f", φ = {phi(stem)}", fontsize=9)
        tab = r.crossing_table()
        width = 0.8 / max(1, len(tab))
        for k, p in enumerate(sorted(tab)):
            s, pc, _ = tab[p]
            ax.bar(s + (k - (len(tab) - 1) / 2) * width, pc, width=width, label=f"x/W = {p:g}")
        ax.set_xlabel("aggregate size N_c (20: ≥ 20)")
        ax.set_yscale("log")
    axes[0][0].set_ylabel("% aggregates")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    return savefig(fig, fname, base, names)


def fig_ntot(runs, groups, refs, fname, base, dimless_label):
    groups = [(label, present(runs, names)) for label, names in groups]
    groups = [(label, names) for label, names in groups if names]
    if not groups:
        return None
    fig, axes = plt.subplots(1, len(groups), figsize=(4 * len(groups), 3.2), squeeze=False)
    for ax, (label, names) in zip(axes[0], groups):
        for stem in names:
            r = runs[stem]
            t, n = r.ntot()
            ref = refs.get(family(stem), math.nan)
            ax.plot(r.t_dimless(t), n / ref, label=f"{case_label(stem)}, φ = {phi(stem)}")
        ax.axhline(1, color="k", lw=0.5, gid=REFERENCE)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel(dimless_label)
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel("N̄_tot = N_tot / N_tot,ref(φ = 0)")
    return savefig(fig, fname, base, [s for _, names in groups for s in names])


def fig_profiles(runs, groups, fname, base, ylabel):
    groups = [(label, present(runs, names)) for label, names in groups]
    groups = [(label, names) for label, names in groups if names]
    if not groups:
        return None
    fig, axes = plt.subplots(1, len(groups), figsize=(4 * len(groups), 3.2), squeeze=False)
    for ax, (label, names) in zip(axes[0], groups):
        fluid_done = False
        for stem in names:
            r = runs[stem]
            y = col(r.prof, P_Y, P_R)
            vp = col(r.prof, P_VP)
            uf = col(r.prof, P_UF)
            if y is None or vp is None:
                continue
            if col(r.prof, P_Y) is None:
                ylabel = "r / R"
            ax.plot(vp, y, "o-", ms=2, label=f"{case_label(stem)}, φ = {phi(stem)}: particles")
            if uf is not None and not fluid_done:
                ax.plot(uf, y, "k--", lw=1, label=f"{case_label(stem)}: fluid")
                fluid_done = True
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("v_x / U")
        ax.legend(fontsize=6)
    axes[0][0].set_ylabel(ylabel)
    return savefig(fig, fname, base, [s for _, names in groups for s in names])


def fig_pressure(runs, names, fname, base):
    names = present(runs, names)
    if not names:
        return None
    fig, ax = plt.subplots(figsize=(5, 3.2))
    for stem in names:
        r = runs[stem]
        t = col(r.pres, DP_TIME)
        dp = col(r.pres, DP_RATIO)
        if t is not None and dp is not None:
            ax.plot(r.t_dimless(t), dp, label=case_label(stem))
    ax.set_xlabel("t_3D = U t / (2R)")
    ax.set_ylabel("Δp / Δp0")
    ax.legend(fontsize=7)
    return savefig(fig, fname, base, names)


def fig_fluid_profile(runs, names, fname, base):
    names = present(runs, names)
    if not names:
        return None
    fig, ax = plt.subplots(figsize=(4.5, 3.2))
    for stem in names:
        r = runs[stem]
        t = col(r.fprof, F_TIME)
        y = col(r.fprof, F_Y)
        u = col(r.fprof, F_U)
        if y is None or u is None:
            continue
        last = t == t.max() if t is not None else np.ones_like(y, bool)
        ax.plot(u[last], y[last], "o-", ms=2, label=case_label(stem))
    yy = np.linspace(0, 1, 101)
    ax.plot(2 * (1 - (2 * yy - 1) ** 2), yy, "k--", lw=1, label="Hagen–Poiseuille 2U(1−r²/R²)",
            gid=REFERENCE)
    ax.set_xlabel("u_x / U at x/2R = 6")
    ax.set_ylabel("y / 2R")
    ax.legend(fontsize=7)
    return savefig(fig, fname, base, names)


# ----------------------------------------------------------------------------- report
def fmtv(x, spec=".3g"):
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def verdict(ok):
    return "**holds**" if ok is True else ("**does not hold**" if ok is False else "**not measured**")


def monotone_fraction(values):
    """Fraction of consecutive pairs that increase (NaN pairs skipped)."""
    pairs = [(a, b) for a, b in zip(values, values[1:]) if not (math.isnan(a) or math.isnan(b))]
    return sum(b > a for a, b in pairs) / len(pairs) if pairs else math.nan


QUICK_REF_INTRO = """N̄_tot = N_tot/N_tot,ref. The normaliser is the family's steady count without adhesion
where that run exists (`steady_ref/`: the family's φ = 15 deck with γ = 0 and no freeze wall, to
t_2D = 90 or t_3D = 70, its mean after the filling time the flux balance gives, beside
`lbdem check`'s flux-balance count); otherwise the quick reference (`quick_ref/`: γ = 0, the
freeze wall kept, the quick length), whose mean after t_2D = 10 or t_3D = 2 is taken while the
channel still fills, so it is not a steady value and the table says so. The ideal count φV/V_p
is 637 in 2D and 9375 in 3D (physics.md §1.4).
"""


def quick_references(roots, lbdem):
    """The quick page's normalisers: {family: N_tot,ref} and the rows of its table, from the
    first of `roots` (the archive, out/) that holds each run. A steady reference
    (steady_ref/<family>, completed past its filling time) wins over the quick one."""
    refs, rows = {}, []
    fams = set()
    for root in roots:
        for sub in ("quick_ref", "steady_ref"):
            if (root / sub).exists():
                fams |= {d.name for d in (root / sub).iterdir() if d.is_dir()}
    for fam in sorted(fams):
        stem = fam + ("1" if not fam.endswith(("D1", "D2")) else "")
        deck = ROOT / "inputs/paper/quick" / f"{stem}.toml"
        fill = reference_fill(deck)
        sd = run_folder(f"steady_ref/{fam}", *roots)
        qd = run_folder(f"quick_ref/{fam}", *roots)
        mean, drift = math.nan, math.nan
        if (sd / "run.json").exists():
            r = Run(sd, stem)
            if r.status == "completed":
                mean, drift = steady_count(r, fill)
        flux = flux_balance_count(lbdem, deck, NO_ADHESION_NO_FREEZE + (
            ["particles.contact.rolling=none"] if fam.endswith(("D1", "D2")) else []))
        if not math.isnan(mean):
            refs[fam] = mean
            rows.append([fam, fmtv(mean, ".1f"), "steady_ref: no freeze wall, after the filling",
                         fmtv(flux, ".1f"), fmtv(fill, ".1f"), fmtv(drift, ".2g")])
        elif (qd / "run.json").exists():
            r = Run(qd, stem)
            refs[fam] = r.mean_ntot(REF_START[r.dim])
            rows.append([fam, fmtv(refs[fam], ".1f"),
                         f"quick_ref: mean after t = {REF_START[r.dim]:g}, still filling (not steady)",
                         fmtv(flux, ".1f"), fmtv(fill, ".1f"), "—"])
    return refs, rows


def write_report(sets, refs, stiff, figs, args, ref_rows=()):
    q = sets.get("quick", {})
    L = []
    add = L.append
    add("# Comparison with the seed paper (aggregation and clogging in a microchannel)\n")
    add("Generated by `tools/paper_report.py` from the runs under `out/paper/` as archived in "
        "`docs/paper/runs/` (each completed run's run.json and the columns of its tables that the "
        "page reads; do not edit by hand). Command of this version: `/usr/bin/python3 "
        "tools/paper_report.py "
        + " ".join(args) + "`.\n")
    add(ASSUMPTIONS)
    add("## Runs\n")
    add("| set | case | status | wall s | simulated s | N_tot (end) | frozen (end) | "
        "mean crossing size at x/W = 6 | aggregates ≥ 2 at x/W = 6 |")
    add("|---|---|---|---|---|---|---|---|---|")
    for sname, runs in sets.items():
        for stem, r in sorted(runs.items()):
            t = col(r.series, S_TIME)
            tend = float(t[-1]) if t is not None and len(t) else math.nan
            _, n = r.ntot()
            add(f"| {sname} | {stem} | {r.status} | {fmtv(r.wall, '.0f')} | {fmtv(tend, '.3g')} | "
                f"{fmtv(float(n[-1]) if len(n) else math.nan, '.0f')} | {fmtv(r.frozen_end(), '.0f')} | "
                f"{fmtv(r.mean_crossing_size())} | {fmtv(r.large_fraction())} |")
    add("")
    add(QUICK_REF_INTRO)
    add("| family | N_tot,ref (the normaliser) | from | flux balance (`lbdem check`) | "
        "filled from t_2D / t_3D | relative drift over the window |")
    add("|---|---|---|---|---|---|")
    for row in ref_rows:
        add("| " + " | ".join(row) + " |")
    add("")
    add("## Findings, one by one\n")
    add(READING)
    for text in findings(q, refs, sets.get("quick_walls", {}), sets.get("quick_f4", {})):
        add(text)
    fq = sets.get("full_quick", {})
    if fq:
        add(full_length_findings(fq, refs))
    add("## Figures\n")
    for cap, path in figs:
        add(f"**{cap}**\n\n![{cap}]({path})\n")
    if stiff:
        add("## Stiffness against cost (2D A.4)\n")
        add("Quick 2D A.4 deck, same physical time for every modulus, only E* changed "
            "(`--stiffness`); N̄_tot averaged over the second half of the run, normalised by "
            "the quick reference's steady count; the crossings counted from a third of the run. "
            "The DEM step follows the automatic criteria, so a softer particle takes fewer, "
            "larger steps.\n")
        add("| E* (Pa) | λ | DEM step (s) | wall s | N̄_tot (window) | mean crossing size x/W = 6 | "
            "aggregates ≥ 2 at x/W = 6 | frozen (end) |")
        add("|---|---|---|---|---|---|---|---|")
        ref = refs.get("2d_A", math.nan)
        for label, r in stiff:
            dts = [d for d in r.json.get("derived", {}).items() if d[0] == "DEM step"]
            dt = dts[0][1]["value"] if dts else math.nan
            E = float(label)
            add(f"| {E:.3g} | {E / (2600 * U['A'] ** 2):.4g} | {fmtv(dt)} | {fmtv(r.wall, '.0f')} | "
                f"{fmtv(r.mean_ntot(r.t_end_dimless() / 2) / ref)} | {fmtv(r.mean_crossing_size())} | "
                f"{fmtv(r.large_fraction())} | {fmtv(r.frozen_end(), '.0f')} |")
        add("")
        add("![stiffness](paper/stiffness.png)\n")
    (DOCS / "paper-comparison.md").write_text("\n".join(L) + "\n")
    print(f"wrote {DOCS / 'paper-comparison.md'}")


def clog_time(r, share=0.95):
    """First t_2D from which every later row has ≥ share of the particles wall-attached."""
    t, n = r.ntot()
    w = col(r.agg, A_WALL)
    if w is None or len(t) == 0:
        return math.nan
    frac = np.where(n > 0, w / np.maximum(n, 1), 0.0)
    bad = np.nonzero(frac < share)[0]
    k = 0 if len(bad) == 0 else bad[-1] + 1
    return float(r.t_dimless(t[k])) if k < len(t) else math.nan


def full_length_findings(fq, refs):
    """The quick decks run for the paper's full physical time (--full-quick)."""
    t = ["## Full physical time at the quick decks' stiffness (--full-quick)\n",
         "The quick decks (E*/100) run towards the paper's full length (t_2D = 116 for A.4, 235 "
         "for C.4), N̄_tot normalised by the quick reference's steady count. A run marked "
         "*interrupted* stopped at the time shown (SIGTERM: a checkpoint from which "
         "`lbdem run DECK --restart` continues). Both runs started with the single-rate binary and "
         "were continued from their checkpoints with the multi-rate one "
         "(`particles.time_step.multirate`, same physics to 10⁻⁹ d: docs/dem.md); C.4 was "
         "stopped and continued once more at t = 2.08 s, with a later build of the same physics "
         "(32a957c). On one core at a load of 2–4, A.4 took 1.8 h and C.4 3.3 h of wall time "
         "in all (run.json sums the segments).\n",
         "| case | status | t_2D reached | N̄_tot (t_2D ≥ 10) | N̄_tot (end) | wall-attached share "
         "(end) | frozen (end) | clogged from t_2D (≥ 95 % wall-attached) | injection delays | "
         "mean crossing size x/W = 6 |", "|---|---|---|---|---|---|---|---|---|---|"]
    clog = {}
    for stem, r in sorted(fq.items()):
        tt, n = r.ntot()
        ref = refs.get(family(stem), math.nan)
        w = r.wall_particles_end()
        share = w / n[-1] if len(n) and n[-1] > 0 else math.nan
        delays = col(r.series, S_DELAYS)
        clog[stem] = clog_time(r)
        t.append(f"| {stem} | {r.status} | {fmtv(r.t_end_dimless(), '.1f')} | "
                 f"{fmtv(r.mean_ntot(10.0) / ref)} | "
                 f"{fmtv(float(n[-1]) / ref if len(n) else math.nan)} | {fmtv(share)} | "
                 f"{fmtv(r.frozen_end(), '.0f')} | {fmtv(clog[stem], '.1f')} | "
                 f"{fmtv(float(delays[-1]) if delays is not None and len(delays) else math.nan, '.0f')} | "
                 f"{fmtv(r.mean_crossing_size())} |")
    ok = None if "2d_C4" not in clog else bool(not math.isnan(clog["2d_C4"]))
    others = [f"{k} (from t_2D = {fmtv(v, '.1f')})" for k, v in sorted(clog.items())
              if k != "2d_C4" and not math.isnan(v)]
    t.append(f"\nFinding 3 at full length: C.4 clogs (every particle in the channel attached to "
             f"the wall from some t_2D on, the inlet crowded so that injection is delayed): "
             f"{verdict(ok)}. "
             + (f"At the quick decks' stiffness {', '.join(others)} clog(s) too, which the paper "
                "does not report for A.4: E*/100 particles stick far more easily (the sticking "
                "velocity grows as E*^(-1/3), 4.6×), so clogging comes earlier and at lower Re; "
                "once clogged, nothing moves (kinetic energy ≈ 10⁻³⁷ J) and the rest of the run "
                "only keeps the clog.\n" if others else "\n"))
    return "\n".join(t)


STAT_START = {2: 6.0, 3: 2.0}  # the quick decks' [analysis] start, in t_2D and t_3D
REF_START = {2: 10.0, 3: 2.0}  # the reference's steady count: after the filling (Fig. 7)


# Finding 5 like for like (issue 18 item 4): the one-way deck (freeze wall) also with the
# two-way deck's adhesive wall, and the two-way deck (adhesive wall) also with the freeze wall.
WALL_SWAPS = {"3d_A4_adhesive": ["particles.walls.freeze=false"],
              "3d_D1_freeze": ["particles.walls.freeze=true"]}


def finding5(q, qw):
    """Finding 5 (two-way coupling delays deposition) as the decks have it and like for like:
    one-way 3D A.4 against two-way D.1 with both walls freezing and with both adhesive (the
    decks' pair compares a freeze wall with an adhesive one, which builds the answer in)."""
    t = ["### 5. Two-way coupling delays deposition (paper: Figs. 12–13)\n",
         "The decks' pair compares the one-way freeze wall (every particle that touches it stays) "
         "with the two-way adhesive wall (JKR: a particle can leave it again), which builds a "
         "difference in; the like-for-like pairs run each deck with the other's wall model too "
         "(`quick_walls/`, one seed each, so no interval: a difference of a few particles is "
         "within one run's scatter).\n",
         "| walls | one-way A.4: wall-attached (end) | two-way D.1: wall-attached (end) | "
         "first deposit t_3D, one-way | two-way | two-way fewer |", "|---|---|---|---|---|---|"]
    pairs = [("as the decks: one-way freeze, two-way adhesive", q.get("3d_A4"), q.get("3d_D1"),
              False),
             ("both freeze", q.get("3d_A4"), qw.get("3d_D1_freeze"), True),
             ("both adhesive", qw.get("3d_A4_adhesive"), q.get("3d_D1"), True)]
    like = []
    for label, a, d, fair in pairs:
        if not (a and d):
            continue
        wa, wd = a.wall_particles_end(), d.wall_particles_end()
        fewer = None if math.isnan(wa) or math.isnan(wd) else bool(wd < wa)
        if fair and fewer is not None:
            like.append(fewer)
        t.append(f"| {label} | {fmtv(wa, '.0f')} | {fmtv(wd, '.0f')} | "
                 f"{fmtv(a.first_deposit_time())} | {fmtv(d.first_deposit_time())} | "
                 f"{'—' if fewer is None else 'yes' if fewer else 'no'} |")
    if len(like) == 2:
        ok = True if all(like) else False if not any(like) else None
        why = ("two-way has fewer wall-attached particles with either wall model" if ok else
               "two-way has as many or more with either wall model" if ok is False else
               "the two wall models disagree")
    else:
        ok, why = None, "the like-for-like runs are missing"
    v = "**cannot tell**" if len(like) == 2 and ok is None else verdict(ok)
    t.append(f"\nVerdict, like for like ({why}): {v}.\n")
    return "\n".join(t)


# Finding 4 like for like (issue 18 item 4): 2D against 3D over the same flow-through times and
# the same core of the section. The 3D quick runs end at t_3D = 4 with statistics from 2; by then
# x/2R = 6 is reached only from r < R/2, and 2D x/H = 6 by no particle at all (its fastest move
# at 1.5 U). So both are read at x/W = 4 over t·U/W in [2, 4] and the core ξ ≤ 0.5 (2D
# |2(y − y_c)/H| ≤ 0.5, 3D r/R ≤ 0.5), which particles injected early enough reach in both.
F4 = {"start": 2.0, "end": 4.0, "plane": 4.0, "core": 0.5}
EVENTS = ["analysis.crossing_events=true"]


def f4_sets():
    """The 2D quick A decks over the 3D quick window, with crossing events."""
    return EVENTS + [f"simulation.end_time={F4['end'] * H / U['A']:.6g}",
                     f"analysis.start={F4['start'] * H / U['A']:.6g}"]


def core_crossing_sizes(r, window=F4):
    """The sizes of the forward crossings of plane x/W = window['plane'] in the core ξ ≤
    window['core'] between t·U/W = start and end (crossing_events.csv); [] without events.
    (Backward crossings, rare in these flows, are left out of the sample.)"""
    ev = r.events
    t, pl, sz, dr, xi = (col(ev, c) for c in (E_TIME, E_PLANE, E_SIZE, E_DIR, E_XI))
    if t is None or pl is None or sz is None or dr is None or xi is None or not len(t):
        return []
    td = r.t_dimless(t)
    m = ((np.abs(pl - window["plane"]) < 1e-9) & (xi <= window["core"]) & (dr > 0)
         & (td >= window["start"] - 1e-9) & (td <= window["end"] + 1e-9))
    return [float(v) for v in sz[m]]


def finding4_like(q, q4):
    """Finding 4's size part like for like: 2D (quick_f4) against 3D (quick) A.1–A.4 at x/W = 4,
    core ξ ≤ 0.5, t·U/W in [2, 4]; each mean with the 95 % interval of its crossings' sampling
    (one seed: the crossings of one run, not the seed-to-seed scatter)."""
    t = ["Like for like (x/W = 4, the core ξ ≤ 0.5 of the section, t·U/W from 2 to 4 in both: "
         "2D the quick A decks rerun over the 3D quick window, `quick_f4/`; the mean size of the "
         "crossings, number-weighted, with the 95 % interval of the crossings' sampling in each "
         "run, one seed):\n",
         "| case | 2D mean size | crossings | 3D mean size | crossings | 3D − 2D [95 %] | reading |",
         "|---|---|---|---|---|---|---|"]
    reads = []
    for k in "1234":
        a, b = q4.get(f"2d_A{k}"), q.get(f"3d_A{k}")
        if not (a and b):
            continue
        sa, sb = core_crossing_sizes(a), core_crossing_sizes(b)
        if len(sa) < 2 or len(sb) < 2:
            continue
        d, lo, hi = ss.diff_ci(sa, sb)
        v = ss.increase_verdict(lo, hi, MARGIN * abs(ss.mean_sd(sa)[0]))
        reads.append(v)
        t.append(f"| A.{k} | {ss.pm(*ss.mean_ci(sa)[:2])} | {len(sa)} | "
                 f"{ss.pm(*ss.mean_ci(sb)[:2])} | {len(sb)} | {fmtv(d, '+.3g')} "
                 f"[{fmtv(lo, '+.3g')}, {fmtv(hi, '+.3g')}] | {v} |")
    if not reads:
        return [], None
    ok = (True if all(v == ss.HOLDS for v in reads) else
          False if any(v == ss.FAILS for v in reads) else None)
    return t, ok


def findings(q, refs, qw=None, q4=None):
    out = []

    def nbar(stem):
        r = q.get(stem)
        if not r:
            return math.nan
        return r.mean_ntot(STAT_START[r.dim]) / refs.get(family(stem), math.nan)

    # 1. aggregates grow with φ and Re
    rows = []
    incr_phi, incr_re = [], []
    for s in "ABC":
        sizes = [q[f"2d_{s}{k}"].mean_crossing_size() if f"2d_{s}{k}" in q else math.nan
                 for k in "1234"]
        rows.append((s, sizes))
        incr_phi.append(monotone_fraction(sizes))
    for k in "1234":
        sizes = [q[f"2d_{s}{k}"].mean_crossing_size() if f"2d_{s}{k}" in q else math.nan
                 for s in "ABC"]
        incr_re.append(monotone_fraction(sizes))
    fphi = np.nanmean(incr_phi) if not all(math.isnan(x) for x in incr_phi) else math.nan
    fre = np.nanmean(incr_re) if not all(math.isnan(x) for x in incr_re) else math.nan
    ok = None if math.isnan(fphi) else bool(fphi >= 0.75 and fre >= 0.5)
    t = ["### 1. Aggregates grow with φ and with Re (paper: Figs. 3–6)\n",
         "Mean aggregate size crossing x/H = 6 (aggregate-number weighted, the paper's Eq. 11 "
         "counts), quick 2D runs:\n", "| Re | φ = 15 | 150 | 1500 | 15000 |", "|---|---|---|---|---|"]
    for s, sizes in rows:
        t.append(f"| {RE[s]} | " + " | ".join(fmtv(v) for v in sizes) + " |")
    t.append(f"\nFraction of steps in φ that increase the size: {fmtv(fphi)}; in Re: {fmtv(fre)}. "
             f"Verdict: {verdict(ok)}.\n")
    out.append("\n".join(t))

    # 2. wall deposition from φ = 1500 (a monolayer)
    t = ["### 2. Wall deposition, a monolayer, at high adhesion (paper: from φ = 1500; Fig. 5 "
         "also at φ > 150 for Re = 1.5)\n",
         "Frozen (wall-deposited) particles at the end and the monolayer coverage n_frozen·d/(2L) "
         "of the two walls:\n", "| Re | φ = 15 | 150 | 1500 | 15000 |", "|---|---|---|---|---|"]
    lo, hi = [], []
    for s in "ABC":
        cells = []
        for k in "1234":
            r = q.get(f"2d_{s}{k}")
            f = r.frozen_end() if r else math.nan
            cov = f * 10e-6 / (2 * 2e-3)
            cells.append(f"{fmtv(f, '.0f')} ({fmtv(cov, '.2f')})")
            (lo if k in "12" else hi).append(f)
        t.append(f"| {RE[s]} | " + " | ".join(cells) + " |")
    ok = None
    if lo and hi and not all(math.isnan(x) for x in lo + hi):
        ok = bool(np.nanmean(hi) > 2 * max(1.0, np.nanmean(lo)))
    t.append(f"\nVerdict: deposition rises from φ = 1500: {verdict(ok)}.\n")
    out.append("\n".join(t))

    # 3. C.4 clogs and never reaches steady state
    t = ["### 3. C.4 clogs and never reaches a steady state (paper: Figs. 5d, 7)\n"]
    slopes = {}
    for stem in [f"2d_{s}4" for s in "ABC"] + ["2d_C1"]:
        r = q.get(stem)
        if not r:
            continue
        tt, n = r.ntot()
        if len(tt) < 4:
            continue
        td = r.t_dimless(tt)
        m = td >= td.max() / 2
        ref = refs.get(family(stem), math.nan)
        if m.sum() > 3:
            slopes[stem] = np.polyfit(td[m], n[m] / ref, 1)[0]
    t.append("Slope of N̄_tot per unit t_2D over the second half of the run: "
             + ", ".join(f"{k}: {fmtv(v)}" for k, v in slopes.items()) + ".\n")
    ok = None
    if "2d_C4" in slopes:
        others = [abs(v) for k, v in slopes.items() if k != "2d_C4"]
        ok = bool(slopes["2d_C4"] > 0.005 and (not others or slopes["2d_C4"] > 2 * max(others)))
    t.append(f"Verdict (C.4's N̄_tot still rising, clearly faster than the others): {verdict(ok)}.\n")
    out.append("\n".join(t))

    # 4. 3D aggregates larger than 2D and deposit earlier
    t = ["### 4. 3D aggregates are larger than 2D and deposit earlier (paper: Figs. 9–11)\n",
         "| case | mean size x/W = 6, 2D | 3D | first deposit t·U/W, 2D | 3D |", "|---|---|---|---|---|"]
    big, early = [], []
    for k in "1234":
        a, b = q.get(f"2d_A{k}"), q.get(f"3d_A{k}")
        sa = a.mean_crossing_size() if a else math.nan
        sb = b.mean_crossing_size() if b else math.nan
        da = a.first_deposit_time() if a else math.nan
        db = b.first_deposit_time() if b else math.nan
        t.append(f"| A.{k} | {fmtv(sa)} | {fmtv(sb)} | {fmtv(da)} | {fmtv(db)} |")
        if not (math.isnan(sa) or math.isnan(sb)):
            big.append(sb > sa)
        if not (math.isnan(da) or math.isnan(db)):
            early.append(db < da)
    ok = None if not big else bool(sum(big) >= len(big) / 2 and (not early or sum(early) >= len(early) / 2))
    t.append(f"\nVerdict on the decks' own windows (2D x/H = 6 from t_2D = 6 to 15 over the whole "
             f"section, 3D x/2R = 6 from t_3D = 2 to 4, which only r < R/2 reaches: unlike "
             f"windows): {verdict(ok)}.\n")
    like, ok4 = finding4_like(q, q4 or {})
    if like:
        t += like
        v4 = ("**holds**" if ok4 is True else "**does not hold**" if ok4 is False
              else "**cannot tell**")
        t.append(f"\nVerdict like for like, \"3D aggregates are larger\" (holds when every case's "
                 f"interval lies above 0, does not hold when one excludes an increase of "
                 f"{100 * MARGIN:g} %): {v4}.\n")
    out.append("\n".join(t))

    # 5. two-way coupling delays deposition
    out.append(finding5(q, qw or {}))

    # 6. Δp/Δp0 rises, then fluctuates
    t = ["### 6. Δp/Δp0 rises, then fluctuates (paper: Fig. 16)\n"]
    ok = None
    for stem in ("3d_D1", "3d_D2"):
        r = q.get(stem)
        if not r or not r.pres:
            continue
        dp = col(r.pres, DP_RATIO)
        if dp is None or len(dp) < 4:
            continue
        n = len(dp)
        first, last = dp[: max(1, n // 10)].mean(), dp[n // 2:].mean()
        fl = dp[n // 2:].std()
        t.append(f"{stem}: Δp/Δp0 first tenth {fmtv(first, '.4f')}, second half {fmtv(last, '.4f')} "
                 f"± {fmtv(fl, '.2g')} (std).\n")
        ok = bool(last > first) if ok is None else bool(ok and last > first)
    t.append(f"Verdict (rises): {verdict(ok)}.\n")
    out.append("\n".join(t))
    return out


READING = """**How far the quick matrix can answer.** The verdicts below are computed from the quick
decks, which differ from the paper in two ways that matter for these findings. (1) E*/100: the
elastic sticking velocity grows as E*^(-1/3) (4.6×), so at E*/100 even φ = 15 sticks at most
shear-induced approaches (V_s ≈ 3·10⁻⁴ m/s against γ̇d ≈ 7·10⁻⁴ m/s near the wall), which
may flatten the φ dependence the paper reports; the stiffness series at the end measures what
E* changes at φ = 15 000 over the filling (t_2D = 6). (2) Length: t_2D = 15 is 2.2 flow-through times, and N̄_tot is still rising in
every case (finding 3), so C.4's clogging cannot be told apart from the others' slow filling;
in 3D the quick runs end at t_3D = 4, half a flow-through. A verdict here says what these runs
show, not that the paper is wrong.
"""


ASSUMPTIONS = """## Assumptions (every deck states them in its header; physics.md §1.3–1.6)

- **Velocity.** U is the mean inlet velocity, 2.9167, 3.8889 and 5.8333 mm/s (Table 1); the
  inlet profile is the developed parabola with that mean.
- **Reynolds number.** Table 2's Re is a label. ρ_f 2R_cyl U/μ (= ρ_f H U/μ in 2D) gives
  0.972 × the labels (0.729, 0.972, 1.458); the printed ρ_f R_cyl U/μ gives half of that. No
  definition reproduces the labels exactly; the velocities are in the exact ratio 0.75 : 1 : 1.5.
  `lbdem check` on a paper deck prints both beside Table 2's value.
- **Modulus.** E* = λρ_pU² = 6.5 MPa for every row: Table 2's λ reproduces all three velocities
  with that value to 3·10⁻⁵; Table 1's "E = 1 GPa" would give λ = 4.5·10¹⁰. The decks give
  `effective_modulus` (the pair's E*), ν = 0.3.
- **Surface energy.** γ = φρ_pU²R with R = R* = r/2, the paper's symbol list ("effective
  radius"); R = r would double γ. `check` prints φ under both readings.
- **2D.** Circles of a sphere's mass moving in the plane; the solid fraction 0.1 is an area
  fraction of circles (637 particles in the channel), injected at the mean-flux rate
  φUH/(πd²/4) = 928 s⁻¹ at Re 0.75. Table 1's f_add = 6φUR²/d³ is the 3D formula; applied in
  2D it would mean an area fraction near 3.
- **Injection.** Random non-overlapping positions in a one-diameter slab at the inlet, the
  cross-stream position drawn with probability ∝ u_x (flux-weighted: a uniform concentration),
  with the local fluid velocity, reproducible from the deck's seed. A crowded inlet delays a
  particle (counted), never drops it. A particle whose centre passes the outlet is removed.
- **One-way cases** (A–C in 2D, A in 3D): the analytic developed profile stands in for the fluid
  (the paper's assumption), Stokes drag, the paper's freeze wall, no tangential, rolling or
  twisting resistance (its Eqs. 1–2 are "decoupled"); Tsuji damping with e = 0.5 (the paper
  gives no value).
- **Two-way cases** (D.1, D.2): the LBM fluid (TRT, dx = 10 µm ≈ d_p, like the paper's 84 000
  cells), Beetstra drag, Peskin-4 kernel and 4 filter passes, adhesive JKR walls without freeze
  (resuspension possible, as in LIGGGHTS), Mindlin sliding and Dominik–Tielens rolling.
- **Wall times.** The 2D quick runs and 3D A.4, D.1, D.2 ran with the single-rate DEM step
  under a 1-minute load of 4–10; 3D A.1–A.3, the references of 3D A, the stiffness series and
  the full-length runs' continuations ran with multi-rate sub-steps
  (`particles.time_step.multirate`, docs/dem.md: the same answers to 10⁻⁹ d) at a load of 2–4.
  Compare wall times only within one group.
- **Contact integration.** Every run of this page was made before the JKR contact events were
  located inside the step and before the dashpot used the predicted velocity (both are now the
  default: `particles.contact.locate_events`, `particles.contact.damping_velocity`,
  docs/dem.md "Contact events"). At the automatic step those runs' head-on restitution is off
  the converged value by up to 0.06 just above the sticking speed and by up to 0.03 with the
  Tsuji dashpot; today's binary, which also moves the pair by the onset step's displacement
  (the onset dipole), is within 0.005 with the touch anywhere in its step. Rerun a case to see
  the change; its checkpoints continue as written with `--set
  particles.contact.locate_events=false --set particles.contact.damping_velocity=half_step`
  (the dipole belongs to the located onset).
- **Drag update (3D two-way).** The 3D two-way decks now hold each particle's K_p for a fluid
  step (`coupling.drag_update = "fluid_step"`, as CFDEM holds its drag over a coupling
  interval; docs/coupling.md "Drag update"). That lets the multi-rate windows open, and the
  positions differ from the per-sub-step drag by ≈ 4·10⁻⁹ d over 30 fluid steps
  (`test_drag_update`). Every 3D two-way run on this page was made before that, with the
  closure evaluated at every sub-step.
- **DEM step.** lbdem's automatic step (8.1·10⁻⁸ s at E* = 6.5 MPa, set by the Rayleigh
  criterion). Table 1's steps read as U·Δt/H give ≈ 10⁻⁷ s for every case (physics.md §1.6).
- **End times.** t_2D = Ut/H = 116/155/235 (≈ 10 s for every case), t_3D = Ut/(2R) = 50
  (4.29 s at Re 0.75, 2.14 s at Re 1.5; the paper does not state the length scale).
  Statistics start after the filling: t_2D = 10, t_3D = 8 (one flow-through).
- **Quick decks** (`inputs/paper/quick/`): E*/100 (λ/100; the DEM step grows 5×), t_2D = 15
  (statistics from t_2D = 6) or t_3D = 4 (statistics from t_3D = 2: the pipe is still filling,
  so 3D N̄_tot is not a steady value), and dx = 20 µm for the two-way fluid. Softer particles stick more easily (the
  sticking velocity scales as E*^(-1/3)); the stiffness table below measures what that changes.
"""


# ----------------------------------------------------------------------------- seed ensembles
SEED_CASES = "2d_A1,2d_A4,2d_C1,2d_C4"
REF_T2D = 90.0  # the references' length: the filling time (68) and a steady window after it
REF_T3D = 70.0  # 3D: the pipe's filling time (51) and a steady window after it


def steady_ref_sets(fam):
    """--set values of a family's steady reference: no adhesion, no freeze wall, to t_2D =
    REF_T2D or t_3D = REF_T3D."""
    two_d = fam.startswith("2d")
    end = (REF_T2D * H if two_d else REF_T3D * TWO_R) / U[fam.split("_")[1][0]]
    return NO_ADHESION_NO_FREEZE + ["output.vtk=false", f"simulation.end_time={end:.6g}"]


def read_deck(deck):
    """The deck as TOML (tomllib): one reader for the values this tool takes from a deck."""
    return tomllib.loads(Path(deck).read_text())


def seed_label(t2d):
    return "full" if not t2d else f"t2d_{t2d:g}"


def seed_counts(spec, seeds):
    """{case: seeds} from --full's 'CASE[:N],...' (N: that case's seed count, default --seeds;
    a family's reference as 'ref:2d_A:N')."""
    out = {}
    for item in [x for x in spec.split(",") if x]:
        parts = item.split(":")
        ref = parts[0] == "ref"
        name = ":".join(parts[:2]) if ref else parts[0]
        n = parts[2 if ref else 1] if len(parts) > (2 if ref else 1) else ""
        out[name] = int(n) if n else seeds
    return out


def seed_runs(cases, seeds, t2d, out):
    """(deck, out, sets) of every run of the seed ensembles, longest first: each case of
    `cases` (the full decks of inputs/paper/: the paper's stiffness; a list, or {case: seeds})
    for seeds 1..N, ended at t_2D = t2d if given, and one non-adhesive reference per family and
    seed (the family's φ = 15 deck, γ = 0, no freeze wall; {'ref:<family>': N} sets their count)
    to t_2D = REF_T2D, past the filling time the flux balance gives (reference_fill: 68 for the
    paper's channel)."""
    counts = cases if isinstance(cases, dict) else {c: seeds for c in cases}
    runs, refs = [], []
    for stem in [c for c in counts if not c.startswith("ref:")]:
        deck = ROOT / "inputs/paper" / f"{stem}.toml"
        W = H if stem.startswith("2d") else TWO_R
        end = [f"simulation.end_time={t2d * W / U[letter(stem)]:.6g}"] if t2d else []
        # order only: the φ = 15 cases are the longest with the implicit aggregates (C.1 2 257 s,
        # A.1 ≈ 1 600 s, A.4 500–1 150 s, C.4 ≈ 260 s at one thread, 2026-12-25)
        cost = U[letter(stem)] / phi(stem) ** 0.25
        for k in range(1, counts[stem] + 1):
            runs.append((cost, (deck, out / seed_label(t2d) / stem / f"s{k}",
                                end + [f"simulation.seed={k}", "output.vtk=false"])))
    for fam in sorted({family(s) for s in counts if not s.startswith("ref:")}):
        deck = ROOT / "inputs/paper" / f"{fam}1.toml"
        end = REF_T2D * (H if fam.startswith("2d") else TWO_R) / U[fam.split("_")[1][0]]
        for k in range(1, counts.get(f"ref:{fam}", seeds) + 1):
            refs.append((0, (deck, out / "ref" / fam / f"s{k}",
                             NO_ADHESION_NO_FREEZE + [f"simulation.seed={k}", "output.vtk=false",
                                                      f"simulation.end_time={end:.6g}"])))
    return [r for _, r in sorted(runs, key=lambda x: -x[0])] + [r for _, r in refs]


C_OPEN = cc.name("crossings.csv", "size_open")
C_PART = cc.name("crossings.csv", "particles")
S_INJ = cc.name("series.csv", "particles_injected")
SIZE_CLASSES = ss.SIZE_CLASSES
SEED_STAT_START = 10.0  # t_2D: the full decks' [analysis] start (one flow-through)
MARGIN = 0.05  # an increase below 5 % of the lower value is "no increase" (increase_verdict)
SLOPE_MARGIN = 0.02  # N̄_tot rising by less than 0.02 per 100 t_2D is "not rising"


def crossing_classes(r, plane_index=-1):
    """The crossings of one plane (default the last, x/W = 6) in the paper's size classes:
    {'n': aggregates, 'p': particles, 'num': {class: % of aggregates}, 'part': {class: % of
    particles}, 'mean_num': particles per aggregate, 'mean_part': the particle-weighted mean
    size}. The open class (≥ 20) enters the particle-weighted mean with its own mean size."""
    c = r.cross
    plane, size, cnt = col(c, C_PLANE), col(c, C_SIZE), col(c, C_COUNT)
    part = col(c, C_PART)
    if plane is None or size is None or cnt is None or part is None or not len(plane):
        return None
    p0 = sorted(set(plane.tolist()))[plane_index]
    m = plane == p0
    s, n, q = size[m], cnt[m], part[m]
    N, P = n.sum(), q.sum()
    if N == 0:
        return None
    out = {"n": float(N), "p": float(P), "num": {}, "part": {}, "plane": float(p0)}
    for lo, hi, lab in SIZE_CLASSES:
        k = (s >= lo) & (s <= hi)
        out["num"][lab] = 100 * float(n[k].sum()) / N
        out["part"][lab] = 100 * float(q[k].sum()) / P if P > 0 else math.nan
    nz = n > 0
    out["mean_num"] = float(P / N)
    out["mean_part"] = float((q[nz] ** 2 / n[nz]).sum() / P) if P > 0 else math.nan
    return out


def reference_fill(deck):
    """t_2D (channel) or t_3D (pipe) by which the non-adhesive channel holds its steady count
    (flux balance): the slowest injected particles, centres one radius r from the wall, need
    the length over their speed to cross. Channel: u = 6U η(1 − η), η = r/H, so
    (L/H)/(6η(1 − η)); pipe: u = 2U(1 − (1 − η)²), η = r/R, so (L/2R)/(2(1 − (1 − η)²))."""
    t = read_deck(deck)
    g, r = t["geometry"], t["particles"]["diameter"] / 2
    if g.get("shape", "channel") == "pipe":
        R = g["radius"]
        eta = r / R
        return (g["length"] / (2 * R)) / (2 * (1 - (1 - eta) ** 2))
    eta = r / g["height"]
    return (g["length"] / g["height"]) / (6 * eta * (1 - eta))


def steady_count(r, t_fill):
    """A reference run's steady count: (mean N_tot over t ≥ t_fill (t_2D or t_3D), the relative
    drift over that window from a straight-line fit: slope × window / mean); NaN without at
    least four samples there."""
    t, n = r.ntot()
    td = r.t_dimless(t) if len(t) else t
    m = td >= t_fill
    if m.sum() < 4:
        return math.nan, math.nan
    mean = float(n[m].mean())
    slope = np.polyfit(td[m], n[m], 1)[0]
    return mean, float(slope * (td[m][-1] - td[m][0]) / mean)


def flux_balance_count(lbdem, deck, sets):
    """The steady count `lbdem check` predicts by flux balance (one place: the C++)."""
    cmd = [str(lbdem), "check", str(deck)] + [x for kv in sets for x in ("--set", kv)]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True)
    except OSError:  # no binary (a report made elsewhere): the page shows "—"
        return math.nan
    for ln in (p.stdout + p.stderr).splitlines():
        if "steady count by flux balance" in ln:
            return float(ln.split("balance")[1].split()[0])
    return math.nan


# The run archive: what the seed statistics read from each completed run of out/paper/seeds/
# (its run.json and the columns of ARCHIVE_TABLES, every row as lbdem wrote it, gzipped), kept
# under docs/paper/seed_runs/ in the same folders and committed. out/ does not outlive a machine;
# the archive lets a campaign span sessions and machines, and the page is made from it alone.
ARCHIVE_TABLES = {
    "series.csv": (S_TIME, S_N, S_NTOT, S_FROZEN, S_WALL, S_INJ, S_DELAYS),
    "aggregates.csv": (A_TIME, A_NTOT, A_WALL),
    "crossings.csv": None,  # every column
    # the comparison page's figures (small tables, every column)
    "profiles.csv": None,
    "pressure.csv": None,
    "fluid_profile.csv": None,
    "crossing_events.csv": None,
}
# The comparison page's run sets, archived the same way under docs/paper/runs/<set>/<case>.
QUICK_SETS = ("quick", "quick_ref", "steady_ref", "quick_walls", "quick_f4", "full",
              "full_quick", "stiffness")


def archive_dir():
    return DOCS / "paper" / "seed_runs"


def quick_archive_dir():
    return DOCS / "paper" / "runs"


def run_folder(name, *roots):
    """The first of root/name that holds a run.json: the archive (completed runs) before out/
    (where an unfinished one is); the last candidate if none does."""
    for r in roots:
        if (r / name / "run.json").exists():
            return r / name
    return roots[-1] / name


def archive_run(src, dst):
    """Archive one completed run of `src` in `dst`; False if `dst` holds it already (the same
    run.json)."""
    rj = (src / "run.json").read_text()
    if (dst / "run.json").exists() and (dst / "run.json").read_text() == rj:
        return False
    dst.mkdir(parents=True, exist_ok=True)
    for name, keep in ARCHIVE_TABLES.items():
        rows = csv_rows(src / name)
        if not rows:
            continue
        idx = (range(len(rows[0])) if keep is None
               else [rows[0].index(c) for c in keep if c in rows[0]])
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        for r in rows:
            w.writerow([r[i] for i in idx])
        # mtime 0: the same run gives the same bytes
        with open(dst / (name + ".gz"), "wb") as raw, \
                gzip.GzipFile(fileobj=raw, mode="wb", mtime=0, filename="") as g:
            g.write(buf.getvalue().encode())
    (dst / "run.json").write_text(rj)  # last: a folder with its run.json is whole
    return True


def archive_runs(src_root, dst_root):
    """Archive every completed run under `src_root` (mirrored under `dst_root`); how many were
    new or changed."""
    n = 0
    for rj in sorted(src_root.rglob("run.json")) if src_root.exists() else []:
        if run_status(rj.parent) == "completed":
            n += archive_run(rj.parent, dst_root / rj.parent.relative_to(src_root))
    return n


class Ensemble:
    """The seeds of one case: the completed runs of the archive folder `d` (<label>/<stem>/s<k>)
    and the unfinished ones of the run tree's folder `live` (out/, if given)."""

    def __init__(self, d, stem, live=None):
        self.stem = stem

        def seeds(folder):
            return [Run(p, stem) for p in sorted(folder.glob("s*"), key=lambda p: int(p.name[1:]))
                    if (p / "run.json").exists()]
        self.runs = [r for r in seeds(d) if r.status == "completed"]  # what the statistics use
        done = {r.out.name for r in self.runs}
        self.unfinished = [r for r in (seeds(live) if live is not None else [])
                           if r.status != "completed" and r.out.name not in done]

    def values(self, f):
        return [f(r) for r in self.runs]

    def ci(self, f, floor=0.0):
        return ss.mean_ci(self.values(f), floor)


def seed_ref(d, stem, t_fill):
    """Per seed of a reference: steady_count over t_2D ≥ t_fill."""
    e = Ensemble(d, stem)
    return e, [steady_count(r, t_fill) for r in e.runs]


def sealed_time(r):
    """t_2D from which no particle entered to the end although injection was due (injected
    constant, delays growing); NaN if particles entered until the end."""
    t, inj, dl = col(r.series, S_TIME), col(r.series, S_INJ), col(r.series, S_DELAYS)
    if t is None or inj is None or dl is None or len(t) < 3:
        return math.nan
    changed = np.nonzero(np.diff(inj) > 0)[0]
    k = changed[-1] + 1 if len(changed) else 0
    if k >= len(t) - 1 or dl[-1] <= dl[k]:
        return math.nan
    return float(r.t_dimless(t[k]))


def band(ens, ref_mean):
    """(t_2D grid, mean, half-width) of N_tot(t)/ref_mean over the seeds (common rows)."""
    curves = []
    for r in ens.runs:
        t, n = r.ntot()
        if len(t):
            curves.append((r.t_dimless(t), n / ref_mean))
    if not curves:
        return np.array([]), np.array([]), np.array([])
    tmax = min(c[0][-1] for c in curves)
    grid = np.linspace(0, tmax, 400)
    ys = np.array([np.interp(grid, c[0], c[1]) for c in curves])
    m = ys.mean(axis=0)
    h = (ss.t975(len(ys) - 1) * ys.std(axis=0, ddof=1) / math.sqrt(len(ys))
         if len(ys) > 1 else np.full_like(m, np.nan))
    return grid, m, h


def seeds_figures(ens, refs, fill, flux, label, base):
    figs = []
    stems_ = [s for s in ens if ens[s].runs]
    if stems_:
        n = len(stems_)
        fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.0), sharey=True, squeeze=False)
        labs = [c[2] for c in SIZE_CLASSES]
        x = np.arange(len(labs))
        for ax, stem in zip(axes[0], stems_):
            for off, key, name in ((-0.2, "num", "% aggregates"), (0.2, "part", "% particles")):
                ms = [ens[stem].ci(lambda r, c=c: (crossing_classes(r) or {key: {c: math.nan}})
                                   [key][c]) for c in labs]
                err = [m[1] if math.isfinite(m[1]) else 0.0 for m in ms]  # one seed: none
                ax.bar(x + off, [m[0] for m in ms], width=0.4, yerr=err, capsize=2, label=name)
            ax.set_xticks(x, labs)
            ax.set_title(f"{case_label(stem)}, φ = {phi(stem)}, {len(ens[stem].runs)} seed{'s' if len(ens[stem].runs) != 1 else ''}",
                         fontsize=9)
            ax.set_xlabel("aggregate size N_c at x/H = 6")
            ax.set_yscale("log")
        axes[0][0].set_ylabel("% (mean, 95 % interval)")
        axes[0][0].legend(fontsize=7)
        figs.append(("Figs. 6/11 analogue: the size classes crossing x/H = 6, number- and "
                     "particle-weighted, mean and 95 % interval over the seeds",
                     savefig(fig, f"seeds_{label}_classes.png", base, stems_)))
    groups = [(f"Re = {RE[k]}", [s for s in stems_ if letter(s) == k and family(s) in refs])
              for k in "ABC"]  # N̄_tot needs the family's steady reference
    groups = [(g, ss_) for g, ss_ in groups if ss_]
    if groups:
        fig, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups), 3.2), squeeze=False)
        for ax, (g, names) in zip(axes[0], groups):
            for stem in names:
                ref = refs.get(family(stem), (math.nan,))[0]
                t, m, h = band(ens[stem], ref)
                line, = ax.plot(t, m, label=f"{case_label(stem)}, φ = {phi(stem)}")
                ax.fill_between(t, m - h, m + h, color=line.get_color(), alpha=0.25, lw=0, gid=BAND)
            ax.axhline(1, color="k", lw=0.5, gid=REFERENCE)
            ax.set_title(g, fontsize=9)
            ax.set_xlabel("t_2D = U t / H")
            ax.legend(fontsize=7)
        axes[0][0].set_ylabel("N̄_tot = N_tot / N_tot,ref (steady)")
        figs.append(("Fig. 7 analogue: N̄_tot against t_2D, mean and 95 % band over the seeds, "
                     "normalised by the steady non-adhesive count",
                     savefig(fig, f"seeds_{label}_ntot.png", base,
                             [s for _, names in groups for s in names])))
    if refs:
        fams = sorted(refs)
        fig, axes = plt.subplots(1, len(fams), figsize=(4.2 * len(fams), 3.2), squeeze=False)
        for ax, fam in zip(axes[0], fams):
            e = refs[fam][2]
            t, m, h = band(e, 1.0)
            stem = fam + "1"
            line, = ax.plot(t, m, label=f"{case_label(stem)} without adhesion, "
                            f"{len(e.runs)} seed{'s' if len(e.runs) != 1 else ''}")
            ax.fill_between(t, m - h, m + h, color=line.get_color(), alpha=0.25, lw=0, gid=BAND)
            ax.axhline(flux[fam], color="k", ls="--", lw=0.8, gid=REFERENCE,
                       label=f"flux balance {flux[fam]:.1f}")
            ax.axvline(fill[fam], color="k", ls=":", lw=0.8, gid=REFERENCE,
                       label=f"filled, t_2D = {fill[fam]:.0f}")
            ax.set_xlabel("t_2D = U t / H")
            ax.set_ylabel("N_tot")
            ax.legend(fontsize=7)
        figs.append(("The non-adhesive reference: N_tot against t_2D beside the flux balance",
                     savefig(fig, "seeds_reference.png", base.parent,
                             [f + "1" for f in fams])))
    return figs


BUILDS_NOTE = """(builds: run.json's `versions.build`, the source revision each run's binary was
built from; "before build ids" for runs made before run.json recorded it, 2026-12-25.)
"""


def run_builds(runs):
    """The distinct source revisions of `runs` (run.json versions.build), with their counts."""
    from collections import Counter
    c = Counter(r.json.get("versions", {}).get("build", "before build ids") for r in runs)
    return ", ".join(f"{b} ×{n}" if n > 1 else b for b, n in sorted(c.items())) or "—"


def seeds_report(cases, seeds, t2d, out, argv, lbdem):
    """docs/paper-seeds.md from out/seeds/: the 2D findings 1–3 from N seeds per case."""
    label = seed_label(t2d)
    arch = archive_dir()
    n_new = archive_runs(out, arch)
    print(f"archived {n_new} run(s) in {arch}")
    base = out / label
    ens = {s: Ensemble(arch / label / s, s, base / s) for s in cases}
    refs, fill, flux = {}, {}, {}
    for fam in sorted({family(s) for s in cases}):
        deck = ROOT / "inputs/paper" / f"{fam}1.toml"
        fill[fam] = reference_fill(deck)
        flux[fam] = flux_balance_count(lbdem, deck, NO_ADHESION_NO_FREEZE)
        e, per = seed_ref(arch / "ref" / fam, fam + "1", fill[fam])
        if e.runs:
            m, h, n = ss.mean_ci([p[0] for p in per])
            refs[fam] = (m, h, e, per)
    figs = seeds_figures(ens, refs, fill, flux, label, base)
    L = []
    add = L.append
    length = "the paper's full length" if not t2d else f"t_2D = {t2d:g}"
    add("# The 2D findings from seed ensembles at the paper's stiffness\n")
    add("Generated by `tools/paper_report.py` from the runs of `out/paper/seeds/` as archived in "
        "`docs/paper/seed_runs/` (each completed run's run.json and the columns of its tables that "
        "the statistics read; do not edit by hand). Command: `/usr/bin/python3 "
        "tools/paper_report.py " + " ".join(argv) + "`.\n")
    add(SEEDS_INTRO.format(length=length, seeds=seeds, start=SEED_STAT_START,
                           margin=100 * MARGIN))
    add("## Runs\n")
    add("| case | seeds completed | t_2D reached | wall s per run (median) | crossings at x/H = 6 "
        "per run | builds |")
    add("|---|---|---|---|---|---|")
    missing = [case_label(s_) for s_, e in ens.items() if not e.runs and not e.unfinished]
    for stem, e in ens.items():
        if not e.runs and not e.unfinished:
            continue
        walls = sorted(r.wall for r in e.runs)
        done = len(e.runs)
        add(f"| {case_label(stem)} | {done} of {done + len(e.unfinished)} | "
            f"{fmtv(min((r.t_end_dimless() for r in e.runs), default=math.nan), '.1f')} | "
            f"{fmtv(walls[len(walls) // 2] if walls else math.nan, '.0f')} | "
            f"{ss.pm(*e.ci(lambda r: (crossing_classes(r) or {'n': math.nan})['n'])[:2], '.0f')} | "
            f"{run_builds(e.runs)} |")
    add("")
    add(BUILDS_NOTE)
    if missing:
        add(f"Not run yet: {', '.join(missing)} (its contrasts are left out).\n")
    add("## The steady reference\n")
    add(REF_INTRO)
    add("| family | flux balance (`lbdem check`) | filled from t_2D | steady N_tot,ref (mean over "
        "t_2D ≥ filled, 95 % over seeds) | relative drift over that window | seeds |")
    add("|---|---|---|---|---|---|")
    for fam, (m, h, e, per) in refs.items():
        dm, dh, _ = ss.mean_ci([p[1] for p in per])
        add(f"| {fam} | {fmtv(flux[fam], '.1f')} | {fmtv(fill[fam], '.1f')} | {ss.pm(m, h, '.1f')} | "
            f"{ss.pm(dm, dh, '.2g')} | {len(e.runs)} |")
    add("")
    add("\n".join(seeds_findings(ens, refs)))
    for line in sensitivity_section(arch):
        add(line)
    add("## Figures\n")
    for cap, path in figs:
        add(f"**{cap}**\n\n![{cap}]({path})\n")
    (DOCS / "paper-seeds.md").write_text("\n".join(L) + "\n")
    print(f"wrote {DOCS / 'paper-seeds.md'}")
    return 0


def nc(lab):
    return f"N_c {lab}" if lab.startswith("≥") else f"N_c = {lab}"


def seeds_findings(ens, refs):
    out = []
    have = [s for s in ens if ens[s].runs]

    def contrast(f, lo_stem, hi_stem):
        a, b = ens[lo_stem].values(f), ens[hi_stem].values(f)
        d, lo, hi = ss.diff_ci(a, b)
        base = ss.mean_sd(a)[0]
        return d, lo, hi, ss.increase_verdict(lo, hi, MARGIN * abs(base))

    def pairs():
        ps = []
        for k in "ABC":
            row = sorted([s for s in have if letter(s) == k], key=phi)
            if len(row) >= 2:
                ps.append((f"φ {phi(row[0])} → {phi(row[-1])} at Re = {RE[k]}", row[0], row[-1]))
        for p_ in sorted({phi(s) for s in have}):
            col_ = sorted([s for s in have if phi(s) == p_], key=lambda s: RE[letter(s)])
            if len(col_) >= 2:
                ps.append((f"Re {RE[letter(col_[0])]} → {RE[letter(col_[-1])]} at φ = {p_}",
                           col_[0], col_[-1]))
        return ps

    unlike = set()  # contrasts with a channel clogged in at least half its seeds

    def contrast_table(f, spec, re_too=True):
        rows, verdicts = [], []
        for name, a, b in pairs():
            if not re_too and name.startswith("Re"):
                continue
            d, lo, hi, v = contrast(f, a, b)
            verdicts.append(v)
            clog = "; ".join(f"{case_label(x)} clogged in {k} of {len(ens[x].runs)} seeds"
                             for x in (a, b)
                             for k in [sum(not math.isnan(clog_time(r)) for r in ens[x].runs)] if k)
            if any(2 * sum(not math.isnan(clog_time(r)) for r in ens[x].runs) >= len(ens[x].runs)
                   for x in (a, b)):
                unlike.add(name)
            rows.append(f"| {name} | {fmtv(d, spec)} | [{fmtv(lo, spec)}, {fmtv(hi, spec)}] | {v} | "
                        f"{clog or '—'} |")
        return (["| contrast | increase | 95 % interval | reading | clogged channels (their "
                 "crossings stop at the clog) |", "|---|---|---|---|---|"] + rows,
                ss.combine(verdicts))

    # 1. aggregates grow with φ and Re
    t = ["### 1. Aggregates grow with φ and with Re (paper: Figs. 3–6)\n",
         "The size classes crossing x/H = 6 (the paper reads its Fig. 6 in these classes), "
         "mean ± 95 % interval over the seeds, as % of the aggregates (number-weighted, the "
         "paper's Eq. 11 counts) and as % of the particles:\n",
         "| case | " + " | ".join(f"{nc(c[2])} (aggr.)" for c in SIZE_CLASSES) + " | "
         + " | ".join(f"{nc(c[2])} (part.)" for c in SIZE_CLASSES)
         + " | mean size (aggr.) | mean size (part.) |",
         "|---|" + "---|" * (2 * len(SIZE_CLASSES) + 2)]
    for stem in have:
        e = ens[stem]
        cells = [ss.pm(*e.ci(lambda r, c=c[2], k=k: (crossing_classes(r) or {k: {c: math.nan}})
                             [k][c])[:2], ".3g")
                 for k in ("num", "part") for c in SIZE_CLASSES]
        cells += [ss.pm(*e.ci(lambda r, k=k: (crossing_classes(r) or {k: math.nan})[k])[:2], ".3g")
                  for k in ("mean_num", "mean_part")]
        t.append(f"| {case_label(stem)} | " + " | ".join(cells) + " |")
    tab, v_num = contrast_table(lambda r: (crossing_classes(r) or {"mean_num": math.nan})
                                ["mean_num"], ".3g")
    t += ["\nContrasts of the mean size (number-weighted):\n"] + tab
    tab, v_part = contrast_table(lambda r: (crossing_classes(r) or {"mean_part": math.nan})
                                 ["mean_part"], ".3g")
    t += ["\nContrasts of the mean size (particle-weighted):\n"] + tab
    t.append(f"\nVerdict: number-weighted **{v_num}**, particle-weighted **{v_part}**."
             + (f" Not like for like: {', '.join(sorted(unlike))} compare(s) a channel clogged in "
                "most seeds, whose crossings at x/H = 6 are only those before the clog, with a "
                "flowing one; the paper's Re trend is not tested by them." if unlike else "")
             + "\n")
    out.append("\n".join(t))

    # 2. wall deposition at high adhesion
    t = ["### 2. Wall deposition, a monolayer, at high adhesion (paper: from φ = 1500)\n",
         "Frozen particles (the freeze wall) and wall-attached particles (frozen, and every "
         "particle of an aggregate touching a frozen one) at the end, mean ± 95 % interval; the "
         "monolayer coverage is n_frozen·d/(2L) of the two walls:\n",
         "| case | frozen (end) | coverage | wall-attached (end) |", "|---|---|---|---|"]
    for stem in have:
        e = ens[stem]
        fm, fh, _ = e.ci(lambda r: r.frozen_end())
        t.append(f"| {case_label(stem)} | {ss.pm(fm, fh, '.3g')} | "
                 f"{ss.pm(fm * 10e-6 / 4e-3, fh * 10e-6 / 4e-3, '.2g')} | "
                 f"{ss.pm(*e.ci(lambda r: r.wall_particles_end())[:2], '.3g')} |")
    tab, v_f = contrast_table(lambda r: r.frozen_end(), ".3g", re_too=False)
    t += ["\nContrasts of the frozen count:\n"] + tab
    tab, v_w = contrast_table(lambda r: r.wall_particles_end(), ".3g", re_too=False)
    t += ["\nContrasts of the wall-attached count:\n"] + tab
    t.append(f"\nVerdict: frozen **{v_f}**, wall-attached **{v_w}**.\n")
    out.append("\n".join(t))

    # 3. C.4 clogs and never reaches a steady state
    t = ["### 3. C.4 clogs and never reaches a steady state (paper: Figs. 5d, 7)\n", CLOG_INTRO,
         "| case | N̄_tot (t_2D ≥ 10) | N̄_tot (end) | slope of N̄_tot per 100 t_2D, last half | "
         "seeds clogged (≥ 95 % wall-attached) | clogged from t_2D | seeds with the inlet "
         "sealed | sealed from t_2D | injection delays (end) |", "|---|---|---|---|---|---|---|---|---|"]
    clogged, slopes, clog_p = {}, {}, math.nan
    for stem in have:
        e = ens[stem]
        ref = refs.get(family(stem), (math.nan, math.nan))
        rm, rh = ref[0], ref[1]

        def ratio_ci(f):  # the reference's own interval added in quadrature where it has one
            m, h, n = e.ci(f)
            return m / rm, abs(m / rm) * math.hypot(h / m if m else 0,
                                                    rh / rm if math.isfinite(rh) else 0)

        def slope(r):
            tt, n = r.ntot()
            td = r.t_dimless(tt)
            k = td >= td.max() / 2 if len(td) else td > 0
            return 100 * np.polyfit(td[k], n[k] / rm, 1)[0] if k.sum() > 3 else math.nan
        ct = e.values(clog_time)
        st = e.values(sealed_time)
        kc = sum(not math.isnan(x) for x in ct)
        ks = sum(not math.isnan(x) for x in st)
        clogged[stem] = (kc, len(e.runs))
        slopes[stem] = e.values(slope)
        t.append(f"| {case_label(stem)} | {ss.pm(*ratio_ci(lambda r: r.mean_ntot(SEED_STAT_START)))} | "
                 f"{ss.pm(*ratio_ci(lambda r: float(r.ntot()[1][-1])))} | "
                 f"{ss.pm(*e.ci(slope)[:2], '.2g')} | {kc} of {len(e.runs)} | "
                 f"{ss.pm(*ss.mean_ci(ct)[:2], '.3g')} | {ks} of {len(e.runs)} | "
                 f"{ss.pm(*ss.mean_ci(st)[:2], '.3g')} | "
                 f"{ss.pm(*e.ci(lambda r: float(col(r.series, S_DELAYS)[-1]))[:2], '.3g')} |")
    v = ss.UNCLEAR
    if "2d_C4" in clogged:
        k4, n4 = clogged["2d_C4"]
        ko = sum(k for s_, (k, _) in clogged.items() if s_ != "2d_C4")
        no = sum(n for s_, (_, n) in clogged.items() if s_ != "2d_C4")
        if no and n4:
            p = ss.fisher_greater(k4, n4, ko, no)
            if p < 0.05:
                v = ss.HOLDS
            elif k4 / n4 <= ko / no and ss.wilson(k4, n4)[2] < 0.5:
                v = ss.FAILS
            clog_p = p
    rising = ss.UNCLEAR
    if "2d_C4" in slopes:
        m, h, _ = ss.mean_ci(slopes["2d_C4"])
        rising = ss.increase_verdict(m - h, m + h, SLOPE_MARGIN)
    t.append(f"\nVerdict on \"C.4 clogs (and the others do not)\": **{v}** (Fisher's exact test "
             f"of C.4's clogged seeds against the other cases' pooled, one-sided p = "
             f"{fmtv(clog_p, '.2g')}; holds below 0.05). Verdict on \"C.4's N̄_tot still rises "
             f"at the end\" (the slope's interval above 0; does not hold below "
             f"{SLOPE_MARGIN:g} per 100 t_2D): **{rising}**. " + CLOG_READING + "\n")
    out.append("\n".join(t))
    return out


SEEDS_INTRO = """Each case is the paper deck of `inputs/paper/` as it is (the paper's E* = 6.5 MPa
and γ, today's contact integration: located JKR events, implicit aggregates, the automatic
coupling interval), run to {length} for seeds 1–{seeds} (`simulation.seed`: the injection's
positions and order; the Runs table says how many seeds each case has), one thread per run,
two runs side by side (each run's wall time is its run.json's, as measured, beside the other
run and the session's other work). Statistics start at t_2D =
{start:g} (one flow-through). Every number is a mean over the seeds with its two-sided 95 %
Student-t interval (`tools/seed_stats.py`); a contrast between two cases is Welch's interval of
the difference of their means. A contrast reads **does not hold** when its interval lies
below {margin:g} % of the lower case's mean (an increase that large is excluded), **holds**
when it lies above 0 (and reaches that margin), and **cannot tell** otherwise; a finding holds
when every contrast holds and does not hold when one does not. A contrast with a clogged
channel says so: its crossings stop when the clog forms. This page covers the 2D cases run in seed ensembles so
far; docs/paper-comparison.md keeps the single-seed matrix at E*/100, made with earlier
builds.
"""

SENS_INTRO = """Each reading changes one thing against the default reading of the same deck, at the
same φ and seeds:

- on the quick 2D A decks at the paper's E* (t_2D = 15, crossings of x/H = 6 counted from
  t_2D = 6), against full JKR there: the cohesion law (SJKR as LIGGGHTS has it, `gran cohesion
  sjkr`: F = k·A while overlapping, no pull-off hysteresis, with k mapped from the paper's φ so
  that its largest pull equals full JKR's F_c = 3πγR*, docs/dem.md), and the injection's
  cross-stream sampling (uniform over the section instead of ∝ u_x, which puts more of the
  slow near-wall particles in);
- on the full decks (the seed ensembles' length and window: crossings of x/H = 6 from t_2D = 10
  to the end; the slowest particles, one radius from a wall, reach x/H = 6 at t_2D ≈ 51, so the
  whole cross-section is seen over the last 56 % of the window), against the seed ensemble of
  the same case above: E* = 6.5·10⁴ Pa (the paper's E*/100, the softening of the earlier
  study) at φ = 15 and 150, where the sticking speed (it scales as E*^(-1/3)) is of the order
  of the flow's approach speeds and stiffness can change what sticks.

Mean ± 95 % interval over the seeds; a reading that is not run yet has no row.
"""

REF_INTRO = """N̄_tot = N_tot/N_tot,ref needs the count of the same channel without adhesion, at its
steady state. The reference runs the family's φ = 15 deck with γ = 0 on particles and walls
and without the freeze wall (which stands for adhesion to the wall: with it, the reference
keeps collecting frozen particles and never settles), to t_2D = 90. Its steady count is
the mean over the window after the filling time the flux balance gives (the slowest injected
particles, one radius from a wall, cross the channel in (L/H)/(6η(1−η)), η = r/H), beside
`lbdem check`'s flux-balance prediction; the drift (slope × window / mean) shows whether that
window is steady.
"""

CLOG_INTRO = """Judged on the channel, not on N̄_tot alone: a seed is *clogged* from the first
t_2D after which ≥ 95 % of the particles in the channel are wall-attached to the end; the
inlet is *sealed* from the last injection on, when injections were still due (the injector
delays a particle whose slab is crowded, it never drops one: `particles_inject_delays`).
"""

CLOG_READING = """A sealed inlet stops injection in lbdem; LIGGGHTS's insertion, which the paper
used, skips an insertion that finds no room, so it too would insert fewer once the clog fills
the inlet slab; neither keeps feeding the channel, and a clog that seals the inlet leaves the
count flat (a steady state) once the particles downstream of it have left."""


# The model's sensitivities (issue 18 item 5): one change against the default reading of the
# same deck. deck "quick": inputs/paper/quick at the paper's E* (t_2D = 15, statistics from
# t_2D = 6), whose default is the "jkr" reading; deck "full": the full decks of inputs/paper/,
# whose default is the seed ensemble of the same case (<archive>/full/<case>).
PAPER_E = "particles.effective_modulus=6.5e6"
SENSITIVITIES = [
    # key, label, --set values, the φ digits of the 2D A cases, deck
    ("jkr", "full JKR (the default)", [PAPER_E], "14", "quick"),
    ("sjkr", "SJKR, LIGGGHTS's cohesion (k of the same largest pull)",
     [PAPER_E, 'particles.contact.normal="sjkr"'], "14", "quick"),
    ("uniform", "uniform injection (cross-stream positions uniform, not ∝ u_x)",
     [PAPER_E, 'particles.inject.sampling="uniform"'], "14", "quick"),
    ("soft", "E*/100 = 6.5·10⁴ Pa (full length)", ["particles.effective_modulus=6.5e4"], "12",
     "full"),
]
SENS_DEFAULT = {"quick": ("jkr", "full JKR (the default)"),
                "full": (None, "the paper's E* (the seed ensemble, full length)")}


def sens_deck(deck, k):
    return ROOT / "inputs/paper" / ("quick" if deck == "quick" else "") / f"2d_A{k}.toml"


def sensitivity_runs(seeds, out):
    """(deck, out, sets) of every sensitivity run for seeds 1..N: the full-length ones first,
    then SJKR (the slowest quick ones), then the rest."""
    runs = []
    for key, _, sets, phis, deck in SENSITIVITIES:
        for k in phis:
            for j in range(1, seeds + 1):
                runs.append((sens_deck(deck, k), out / "sens" / key / f"2d_A{k}" / f"s{j}",
                             sets + [f"simulation.seed={j}", "output.vtk=false"]))
    order = {key: (0 if deck == "full" else 1 if key == "sjkr" else 2)
             for key, _, _, _, deck in SENSITIVITIES}
    return sorted(runs, key=lambda r: order[r[1].parent.parent.name])


def sensitivity_section(out):
    """The sensitivity tables, from <archive>/sens/<variant>/<case>/s<k> and, for the full-length
    readings' default, the seed ensembles <archive>/full/<case> (empty if none was run)."""
    if not (out / "sens").exists():
        return ["## The model's sensitivities (2D, Re = 0.75)\n",
                "Not run with the archive's build yet: `tools/paper_report.py --seeds N "
                "--sensitivity K` runs them (the cohesion law, the injection's sampling, E*/100), "
                "and the table appears once their runs are archived.\n"]
    t = ["## The model's sensitivities (2D, Re = 0.75)\n", SENS_INTRO,
         "| reading | deck | case | seeds | mean size (aggr.) | mean size (part.) | "
         "% aggregates ≥ 2 | frozen (end) | wall-attached (end) | wall s per run (median) |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    cc_ = lambda r, f: (crossing_classes(r) or {f: math.nan})[f]  # noqa: E731
    mean = lambda r: cc_(r, "mean_num")  # noqa: E731
    ens, labels = {}, {}

    def row(key, label, deck, k, folder):
        e = Ensemble(folder, f"2d_A{k}")
        if not e.runs or (key, k) in ens:
            return
        ens[(key, k)], labels[key] = e, label
        walls = sorted(r.wall for r in e.runs)
        t.append(f"| {label} | {deck} | {case_label(f'2d_A{k}')} (φ = {PHI[k]}) | {len(e.runs)} | "
                 f"{ss.pm(*e.ci(lambda r: cc_(r, 'mean_num'))[:2])} | "
                 f"{ss.pm(*e.ci(lambda r: cc_(r, 'mean_part'))[:2])} | "
                 f"{ss.pm(*e.ci(lambda r: 100 - cc_(r, 'num')['1'] if crossing_classes(r) else math.nan)[:2])} | "
                 f"{ss.pm(*e.ci(lambda r: r.frozen_end())[:2])} | "
                 f"{ss.pm(*e.ci(lambda r: r.wall_particles_end())[:2])} | "
                 f"{fmtv(walls[len(walls) // 2], '.0f')} |")

    for key, label, _, phis, deck in SENSITIVITIES:
        base, base_label = SENS_DEFAULT[deck]
        for k in phis:
            if base is None and (out / "sens" / key / f"2d_A{k}").exists():
                row(("full", deck), base_label, deck, k, out / "full" / f"2d_A{k}")
            row(key, label, deck, k, out / "sens" / key / f"2d_A{k}")
    t.append("")
    verdicts = []
    for key, label, _, phis, deck in SENSITIVITIES:
        if len(phis) > 1 and (key, phis[0]) in ens and (key, phis[-1]) in ens:
            d, lo, hi = ss.diff_ci(ens[(key, phis[0])].values(mean), ens[(key, phis[-1])].values(mean))
            base = ss.mean_sd(ens[(key, phis[0])].values(mean))[0]
            v = ss.increase_verdict(lo, hi, MARGIN * abs(base))
            verdicts.append(f"- {label}: the mean size (number-weighted) from φ = {PHI[phis[0]]} to "
                            f"{PHI[phis[-1]]} changes by {fmtv(d)} [{fmtv(lo)}, {fmtv(hi)}]: "
                            f"grows with φ **{v}**.")
    for key, label, _, phis, deck in SENSITIVITIES:
        base, base_label = SENS_DEFAULT[deck]
        base = base or ("full", deck)
        if key == base:
            continue
        for k in phis:
            if (key, k) in ens and (base, k) in ens:
                d, lo, hi = ss.diff_ci(ens[(base, k)].values(mean), ens[(key, k)].values(mean))
                verdicts.append(f"- {label} against {base_label} at φ = {PHI[k]}: mean size "
                                f"{fmtv(d, '+.3g')} [{fmtv(lo, '+.3g')}, {fmtv(hi, '+.3g')}].")
    t += ["Readings (95 % Welch intervals over the seeds):\n"] + verdicts + [""]
    return t


def quick_runs(names, full, full_quick, stiffness):
    """(deck, out, sets) of every run of the comparison page, longest first (3D, two-way first:
    with --jobs the short ones fill in beside them): the quick decks `names`, their finding-4
    and finding-5 companions, the quick and steady references, the --full and --full-quick
    runs and (stiffness = (t_2D, moduli)) the stiffness series."""
    quick_dir = ROOT / "inputs/paper/quick"
    runs = []  # (order, run)
    fams = sorted({family(s) for s in names})

    def add(order, deck, out, sets):
        runs.append((order, (deck, out, sets)))

    def weight(stem):  # order only: 3D two-way, 3D, then 2D
        return 0 if stem.startswith("3d_D") else 1 if stem.startswith("3d") else 2
    for stem in names:
        add(weight(stem), quick_dir / f"{stem}.toml", OUT / "quick" / stem,
            EVENTS if stem.startswith("3d_A") else [])
        if stem.startswith("2d_A"):  # finding 4's 2D side over the 3D window
            add(3, quick_dir / f"{stem}.toml", OUT / "quick_f4" / stem, f4_sets())
    for fam in fams:  # non-adhesive references: the family's φ = 15 deck with γ = 0
        stem = fam + ("1" if not fam.endswith(("D1", "D2")) else "")
        # γ = 0 leaves no rolling resistance (Dominik–Tielens k_R ∝ F_c), and the deck
        # check refuses that model without JKR: switch it off in the two-way references
        ref_sets = NO_ADHESION + (["particles.contact.rolling=none"]
                                  if fam.endswith(("D1", "D2")) else [])
        add(weight(stem), quick_dir / f"{stem}.toml", OUT / "quick_ref" / fam, ref_sets)
    # The steady references (issue 18 item 2): the one-way families' φ = 15 deck without
    # adhesion and without the freeze wall, past the flux balance's filling time (the quick
    # references above end while the channel still fills). The two-way references would take
    # hours of live fluid each; they stay the quick ones, and the page says so.
    for fam in [f for f in fams if not f.endswith(("D1", "D2"))]:
        add(weight(fam) - 1, quick_dir / f"{fam}1.toml", OUT / "steady_ref" / fam,
            steady_ref_sets(fam))
    # finding 5 like for like: each side of the pair with the other's wall model too
    for stem, sets_ in WALL_SWAPS.items():
        base = "_".join(stem.split("_")[:2])  # 3d_A4_adhesive: the 3d_A4 deck
        if base in names:
            add(weight(stem), quick_dir / f"{base}.toml", OUT / "quick_walls" / stem, sets_)
    for stem in [s for s in full.split(",") if s]:
        add(-1, ROOT / "inputs/paper" / f"{stem}.toml", OUT / "full" / stem, [])
    for stem in [s for s in full_quick.split(",") if s]:
        full_end = repr(read_deck(ROOT / "inputs/paper" / f"{stem}.toml")["simulation"]["end_time"])
        # N̄_tot is normalised by the quick reference's steady count
        add(-1, quick_dir / f"{stem}.toml", OUT / "full_quick" / stem,
            [f"simulation.end_time={full_end}"])
    if stiffness:
        t2d, moduli = stiffness
        for E in [m for m in moduli.split(",") if m]:
            add(3, quick_dir / "2d_A4.toml", OUT / "stiffness" / f"E{E}",
                [f"particles.effective_modulus={E}", f"simulation.end_time={t2d * H / U['A']:.6g}",
                 f"analysis.start={t2d / 3 * H / U['A']:.6g}"])
    return [r for _, r in sorted(runs, key=lambda x: x[0])]


def main(argv=None):
    global OUT, DOCS, FIG
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--lbdem", default=str(ROOT / "build/release/lbdem"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", default="")
    ap.add_argument("--full", default="")
    ap.add_argument("--full-quick", default="")
    ap.add_argument("--stiffness", action="store_true")
    ap.add_argument("--stiffness-t2d", type=float, default=15.0)
    ap.add_argument("--stiffness-moduli", default="6.5e6,6.5e5,6.5e4,1e9",
                    help="E* values of the stiffness series (Pa)")
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--out-dir", default=str(OUT), help="the runs (default out/paper)")
    ap.add_argument("--docs-dir", default=str(DOCS),
                    help="where paper-comparison.md and paper/*.png go (default docs)")
    ap.add_argument("--seeds", type=int, default=0,
                    help="seed ensembles: run every --full case (default " + SEED_CASES + ") and "
                    "its non-adhesive reference for seeds 1..N and write docs/paper-seeds.md")
    ap.add_argument("--seeds-t2d", type=float, default=0.0,
                    help="with --seeds: end the runs at this t_2D instead of the full length")
    ap.add_argument("--sensitivity", type=int, default=0,
                    help="with --seeds: also run the model's sensitivities (the cohesion law and the "
                    "injection's sampling on the quick 2D A decks, E*/100 on the full ones) for "
                    "this many seeds")
    ap.add_argument("--jobs", type=int, default=1,
                    help="runs at once (each with --threads threads)")
    argv = sys.argv[1:] if argv is None else list(argv)
    a = ap.parse_args(argv)
    OUT, DOCS = Path(a.out_dir).resolve(), Path(a.docs_dir).resolve()
    FIG = DOCS / "paper"
    if a.seeds:
        counts = seed_counts(a.full or SEED_CASES, a.seeds)
        cases = [c for c in counts if not c.startswith("ref:")]
        if not a.report_only:
            runs = (seed_runs(counts, a.seeds, a.seeds_t2d, OUT / "seeds")
                    + sensitivity_runs(a.sensitivity, OUT / "seeds"))
            run_many(a.lbdem, a.jobs, a.threads, a.reuse,
                     not_archived(runs, OUT / "seeds", archive_dir()) if a.reuse else runs)
        return seeds_report(cases, a.seeds, a.seeds_t2d, OUT / "seeds", argv, a.lbdem)
    names = [s for s in a.only.split(",") if s] or stems()
    if not a.report_only:
        runs = quick_runs(names, a.full, a.full_quick,
                          a.stiffness and (a.stiffness_t2d, a.stiffness_moduli))
        run_many(a.lbdem, a.jobs, a.threads, a.reuse,
                 not_archived(runs, OUT, quick_archive_dir()) if a.reuse else runs)
    # Every completed run is archived (docs/paper/runs/), and the page is made from the archive,
    # with the unfinished runs of out/ beside it: a matrix can span sessions and machines.
    qarch = quick_archive_dir()
    n_new = sum(archive_runs(OUT / sname, qarch / sname) for sname in QUICK_SETS)
    print(f"archived {n_new} run(s) in {qarch}")
    sets = {}
    for sname in ("quick", "full", "full_quick", "quick_walls", "quick_f4"):
        names = sorted({p.name for root in (qarch, OUT) if (root / sname).exists()
                        for p in (root / sname).iterdir() if p.is_dir()})
        if names:
            # (quick_walls/<stem>_<wall model>: the run is its deck's case)
            sets[sname] = {nm: Run(run_folder(f"{sname}/{nm}", qarch, OUT),
                                   "_".join(nm.split("_")[:2])) for nm in names}
    refs, ref_rows = quick_references((qarch, OUT), a.lbdem)
    q = sets.get("quick", {})
    base = OUT / "quick"
    figs = []

    def add_fig(caption, path):
        if path is None:
            print(f"skipped (none of its runs): {caption}")
        else:
            figs.append((caption, path))

    if q:
        for s in "ABC":
            add_fig(f"Fig. 6 analogue: %Aggregate at x/H = 2, 4, 6, 2D, Re = {RE[s]} (quick)",
                    fig_aggregates(q, [f"2d_{s}{k}" for k in "1234"], f"2D Re = {RE[s]}",
                                   f"fig6_2d_{s}.png", base))
        add_fig("Fig. 7 analogue: N̄_tot against t_2D (quick)",
                fig_ntot(q, [(f"Re = {RE[s]}", [f"2d_{s}{k}" for k in "1234"]) for s in "ABC"],
                         refs, "fig7_ntot_2d.png", base, "t_2D = U t / H"))
        add_fig("Fig. 8 analogue: particle and fluid velocity profiles, 2D (quick)",
                fig_profiles(q, [(f"Re = {RE[s]}", [f"2d_{s}{k}" for k in "1234"]) for s in "ABC"],
                             "fig8_profiles_2d.png", base, "y / H"))
        add_fig("Fig. 10 analogue: velocity profiles, 3D one-way (quick)",
                fig_profiles(q, [("3D Re = 0.75", [f"3d_A{k}" for k in "1234"])],
                             "fig10_profiles_3d.png", base, "y / 2R"))
        add_fig("Fig. 11 analogue: %Aggregate, 3D one-way (quick)",
                fig_aggregates(q, [f"3d_A{k}" for k in "1234"], "3D one-way, Re = 0.75",
                               "fig11_3d.png", base))
        add_fig("Fig. 13 analogue: one-way (A.4) against two-way (D.1, D.2), 3D (quick)",
                fig_aggregates(q, ["3d_A4", "3d_D1", "3d_D2"], "3D one-way vs two-way",
                               "fig13_oneway_twoway.png", base))
        add_fig("Fig. 15 analogue: fluid velocity at x/2R = 6, two-way (quick)",
                fig_fluid_profile(q, ["3d_D1", "3d_D2"], "fig15_fluid_profile.png", base))
        add_fig("Fig. 16 analogue: Δp/Δp0 against t_3D, two-way (quick)",
                fig_pressure(q, ["3d_D1", "3d_D2"], "fig16_pressure.png", base))
    fq = sets.get("full_quick", {})
    if fq:
        frefs = refs  # the quick references' steady counts (see the --full-quick runs above)
        add_fig("Full physical time at the quick decks' stiffness: N̄_tot against t_2D",
                fig_ntot(fq, [("full length", sorted(fq))], frefs, "fig7_ntot_full.png",
                         OUT / "full_quick", "t_2D = U t / H"))
        add_fig("Full physical time: %Aggregate at x/H = 2, 4, 6",
                fig_aggregates(fq, sorted(fq), "full length (quick stiffness)",
                               "fig6_full.png", OUT / "full_quick"))
    stiff = []
    if (OUT / "stiffness").exists() or (qarch / "stiffness").exists():
        for E in ("6.5e6", "6.5e5", "6.5e4", "1e9"):
            d = run_folder(f"stiffness/E{E}", qarch, OUT)
            if (d / "run.json").exists():
                stiff.append((E, Run(d, "2d_A4")))
        if stiff:
            fig, ax = plt.subplots(figsize=(5, 3.4))
            ref = refs.get("2d_A", math.nan)
            for E, r in stiff:
                ax.scatter(r.wall, r.mean_ntot(r.t_end_dimless() / 2) / ref,
                           label=f"E* = {float(E):.3g} Pa")
            ax.set_title(f"{case_label('2d_A4')} (quick deck), E* varied", fontsize=9)
            ax.set_xscale("log")
            ax.set_xlabel("wall time (s, 2 threads)")
            ax.set_ylabel("N̄_tot over the window")
            ax.legend(fontsize=7)
            savefig(fig, "stiffness.png", OUT / "stiffness", ["2d_A4"])
    write_report(sets, refs, stiff, figs, argv, ref_rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
