#!/usr/bin/python3
"""CTest test_paper_report: tools/paper_report.py --report-only on a small synthetic run tree
(every case of inputs/paper/quick/, the references, two full-length runs, the stiffness series)
whose CSVs have the headers of tools/csv_columns.json — the headers test_csv_columns checks
against a real lbdem run. Asserts that every figure is written, that no axes is empty and that
every legend names its case (check_figure), that no verdict of the page is "not measured", and
that the check refuses an empty axes, a figure with only a guide line, a curve that names no
case, and a profiles.csv with the old lower-case names (the defect that left Figs. 8, 10 and 15
empty). Then --seeds on two synthetic seed trees: one whose sizes and frozen counts grow with
φ and Re and whose C.4 clogs and seals its inlet in every seed (each verdict must read holds,
"still rising" must not), one where every case is alike (must read does not hold); the steady
reference read after the filling and lbdem check's flux balance beside it. Last, --reuse:
completed runs kept, interrupted ones continued from their checkpoints (a stand-in binary).

usage: test_paper_report.py TOOLS_DIR WORK_DIR [LBDEM]"""

import json
import math
import re
import shutil
import sys
from pathlib import Path

import numpy as np

sys.dont_write_bytecode = True  # no __pycache__ in the source tree

tools, work = Path(sys.argv[1]).resolve(), Path(sys.argv[2])
sys.path.insert(0, str(tools))
import csv_columns as cc  # noqa: E402
import paper_report as pr  # noqa: E402

shutil.rmtree(work, ignore_errors=True)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def write_csv(path, header, rows):
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(format(v, ".10g") for v in r) + "\n")


def table(header, **cols):
    """rows for `header` from columns given by name (the rest 0): a typo in a name given here
    that the definition does not have fails at once."""
    for k in cols:
        assert k in header, (k, header)
    n = len(next(iter(cols.values())))
    return [[cols[h][i] if h in cols else 0.0 for h in header] for i in range(n)]


def synthetic_run(d, stem, t_dimless_end, k=1.0, status="completed"):
    """A run folder of `stem` (2d_*, 3d_A*, 3d_D*) up to t_2D or t_3D = t_dimless_end; k scales
    the adhesion-like trends so that the cases differ."""
    d.mkdir(parents=True)
    dim, case = stem.split("_")
    two_way = case.startswith("D")
    W = pr.H if dim == "2d" else pr.TWO_R
    T = t_dimless_end * W / pr.U[pr.letter(stem)]
    groups = ["particles", "particles_injection", "fluid", "analysis"]
    if two_way:
        groups.insert(2, "coupling_two_way")
    n_inf = 600.0 * (1 + 0.1 * k)
    t = np.linspace(0, T, 60)
    n = n_inf * (1 - np.exp(-3 * t / T))
    write_csv(d / "series.csv", cc.series_columns(groups),
              table(cc.series_columns(groups), step=np.arange(len(t)), time=t, particles_n=n,
                    particles_frozen=0.05 * k * n, particles_wall_contacts=0.08 * k * n,
                    particles_inject_delays=np.floor(k * t / T), analysis_n_tot=n))
    ta = np.linspace(0, T, 200)
    na = n_inf * (1 - np.exp(-3 * ta / T))
    h = cc.columns("aggregates.csv")
    write_csv(d / "aggregates.csv", h, table(h, time=ta, n_tot=na, wall_particles=0.1 * k * na))
    h = cc.columns("crossings.csv")
    rows = []
    for p, x in enumerate([2.0, 4.0, 6.0]):
        s = np.arange(1, 21)
        c = np.round(1000 * (0.2 + 0.1 * k) ** (s - 1))
        rows += table(h, plane=[p] * 20, x_over_W=[x] * 20, size=s,
                      size_open=(s == 20).astype(float), count=c,
                      percent_aggregates=100 * c / c.sum())
    write_csv(d / "crossings.csv", h, rows)
    variant = "slab_two_way" if two_way else "slab_one_way"
    h = cc.columns("profiles.csv", variant)
    y = (np.arange(40) + 0.5) / 40
    shape = 1.5 * (1 - (2 * y - 1) ** 2)
    write_csv(d / "profiles.csv", h,
              table(h, bin=np.arange(40), y_over_W=y, particle_vx_over_U=(0.9 - 0.01 * k) * shape,
                    fluid_ux_over_U=shape, particle_samples=np.full(40, 100.0),
                    fluid_samples=np.full(40, 5.0), U=np.full(40, pr.U[pr.letter(stem)])))
    h = cc.columns("pressure.csv")
    write_csv(d / "pressure.csv", h,
              table(h, time=ta, dp=1 + 0.1 * ta / T, dp_over_dp0=1 + 0.1 * ta / T))
    h = cc.columns("fluid_profile.csv")
    yf = (np.arange(25) + 0.5) / 25
    rows = []
    for tb in (T / 2, T):
        rows += table(h, time=np.full(25, tb), y_over_W=yf, ux_over_U=2 * (1 - (2 * yf - 1) ** 2))
    write_csv(d / "fluid_profile.csv", h, rows)
    (d / "run.json").write_text(json.dumps({
        "status": status, "timings": {"wall_s": 100.0 * k},
        "derived": {"DEM step": {"value": 8.1e-8, "unit": "s", "note": ""}}, "results": {}}))


out, docs = work / "out", work / "docs"
stems = pr.stems()
check(len(stems) == 18, f"18 quick decks, found {len(stems)}")
for stem in stems:
    synthetic_run(out / "quick" / stem, stem, 15.0 if stem.startswith("2d") else 4.0,
                  k=1.0 + int(stem[-1]) if not stem.startswith("3d_D") else 4.0)
for fam in sorted({pr.family(s) for s in stems}):
    stem = fam + ("1" if not fam.endswith(("D1", "D2")) else "")
    synthetic_run(out / "quick_ref" / fam, stem, 15.0 if fam.startswith("2d") else 4.0, k=0.5)
# the steady references of the one-way families (2D A to t_2D = 90, 3D A to t_3D = 70): they
# are the normalisers where they exist; the others stay the quick ones, marked as filling
synthetic_run(out / "steady_ref" / "2d_A", "2d_A1", 90.0, k=0.5)
synthetic_run(out / "steady_ref" / "3d_A", "3d_A1", 70.0, k=0.5)
# finding 4 like for like: crossing events of the 3D quick A runs and of the 2D A decks over the
# 3D window (quick_f4/); inside the core, at x/W = 4 and t in [2, 4], 3D crossings are larger
# (sizes 1 + a draw with mean 1.2 against 0.4), and outside it the 2D ones are much larger
# (size 30), which a reading that ignored the region or the window would take in.


def write_events(d, stem, extra_mean, seed):
    rng = np.random.default_rng(seed)
    W, Uc = (pr.H if stem.startswith("2d") else pr.TWO_R), pr.U[pr.letter(stem)]
    n = 3000
    td = rng.uniform(0.0, 6.0, n)
    xi = rng.uniform(0.0, 1.0, n)
    plane = rng.choice([2.0, 4.0, 6.0], n)
    inside = (xi <= 0.5) & (td >= 2) & (td <= 4)
    size = np.where(inside, 1 + rng.poisson(extra_mean, n), 1 + rng.poisson(0.4, n))
    if stem.startswith("2d"):
        size = np.where(inside, size, 30)
    h = cc.columns("crossing_events.csv")
    write_csv(d / "crossing_events.csv", h,
              table(h, time=td * W / Uc, plane=plane / 2 - 1, x_over_W=plane, size=size,
                    direction=np.ones(n), y_over_W=np.full(n, 0.5), xi=xi))


for k in "1234":
    write_events(out / "quick" / f"3d_A{k}", f"3d_A{k}", 1.2, int(k))
    synthetic_run(out / "quick_f4" / f"2d_A{k}", f"2d_A{k}", 4.0, k=1.0 + int(k))
    write_events(out / "quick_f4" / f"2d_A{k}", f"2d_A{k}", 0.4, 10 + int(k))
# finding 5 like for like: with the other deck's wall model, two-way has more wall-attached
# particles (D.1 with the freeze wall, k = 6; A.4 with the adhesive one, k = 3), although the
# decks' own pair (A.4 k = 5 freezing, D.1 k = 4 adhesive) has fewer
synthetic_run(out / "quick_walls" / "3d_D1_freeze", "3d_D1", 4.0, k=6.0)
synthetic_run(out / "quick_walls" / "3d_A4_adhesive", "3d_A4", 4.0, k=3.0)
synthetic_run(out / "full_quick" / "2d_A4", "2d_A4", 116.0, k=4.0, status="interrupted")
synthetic_run(out / "full_quick" / "2d_C4", "2d_C4", 235.0, k=5.0)
for i, E in enumerate(("6.5e6", "6.5e5", "6.5e4", "1e9")):
    synthetic_run(out / "stiffness" / f"E{E}", "2d_A4", 15.0, k=1.0 + i)

rc = pr.main(["--report-only", "--stiffness", "--out-dir", str(out), "--docs-dir", str(docs)])
check(rc == 0, f"paper_report exit {rc}")
expected = ["fig6_2d_A.png", "fig6_2d_B.png", "fig6_2d_C.png", "fig7_ntot_2d.png",
            "fig8_profiles_2d.png", "fig10_profiles_3d.png", "fig11_3d.png",
            "fig13_oneway_twoway.png", "fig15_fluid_profile.png", "fig16_pressure.png",
            "fig7_ntot_full.png", "fig6_full.png", "stiffness.png"]
saved = {s["name"]: s for s in pr.SAVED}
for name in expected:
    check((docs / "paper" / name).is_file(), f"{name} written")
    check(name in saved, f"{name} went through check_figure")
    for k, ax in enumerate(saved.get(name, {}).get("axes", [])):
        check(ax["data"] > 0, f"{name} axes {k} has data")
page = (docs / "paper-comparison.md").read_text() if (docs / "paper-comparison.md").exists() else ""
for name in expected:
    check(f"paper/{name}" in page, f"the page shows {name}")
ref_rows = {ln.split("|")[1].strip(): ln for ln in page.splitlines() if ln.startswith("| 2d_")
            or ln.startswith("| 3d_")}
for fam, stem, fill in (("2d_A", "2d_A1", 68.03), ("3d_A", "3d_A1", 51.02)):
    want, _ = pr.steady_count(pr.Run(out / "steady_ref" / fam, stem), fill)
    ln = ref_rows.get(fam, "")
    check(f"| {fam} | {want:.1f} | steady_ref: no freeze wall" in ln and f"| {fill:.1f} |" in ln,
          f"{fam}'s normaliser is its steady reference after the filling ({want:.1f}): {ln}")
for fam in ("2d_B", "2d_C", "3d_D1"):
    check("still filling (not steady)" in ref_rows.get(fam, ""),
          f"{fam} without a steady reference says its normaliser is not steady")
f4 = page[page.index("### 4. 3D"):page.index("### 5.")] if "### 4. 3D" in page else ""
rows4 = [ln for ln in f4.splitlines() if ln.startswith("| A.") and "[" in ln]
check(len(rows4) == 4 and all(ln.rstrip().endswith("| holds |") for ln in rows4),
      f"finding 4 like for like: four cases, 3D larger in each (the core, x/W = 4, t in [2, 4] "
      f"only):\n{f4}")
check('"3D aggregates are larger" (holds when' in f4 and "): **holds**." in f4,
      f"finding 4's like-for-like verdict holds:\n{f4}")
f5 = page[page.index("### 5. Two-way"):page.index("### 6.")] if "### 5. Two-way" in page else ""
rows5 = {ln.split("|")[1].strip(): ln.split("|")[-2].strip() for ln in f5.splitlines()
         if ln.startswith("| ") and not ln.startswith("| walls")}
check(rows5.get("as the decks: one-way freeze, two-way adhesive") == "yes"
      and rows5.get("both freeze") == "no" and rows5.get("both adhesive") == "no",
      f"finding 5: the decks' pair and both like-for-like pairs read as built: {rows5}")
check("Verdict, like for like (two-way has as many or more with either wall model): "
      "**does not hold**" in f5, f"finding 5's verdict comes from the like-for-like pairs:\n{f5}")
check("| quick_walls | 3d_D1_freeze | completed |" in page, "the like-for-like runs are listed")
check("**not measured**" not in page,
      "every verdict of the page measured (a column lookup that finds nothing says 'not measured')")

# The comparison page's archive: every completed run under docs/paper/runs/, and the page made
# again from the archive alone (out/ gone but for the interrupted run) is the same page.
qa = docs / "paper" / "runs"
check((qa / "quick" / "3d_D1" / "pressure.csv.gz").is_file()
      and (qa / "quick" / "2d_A1" / "profiles.csv.gz").is_file()
      and (qa / "steady_ref" / "3d_A" / "run.json").is_file()
      and (qa / "quick_walls" / "3d_D1_freeze" / "run.json").is_file(),
      "the comparison page's runs are archived with the tables its figures read")
check(not (qa / "full_quick" / "2d_A4").exists(), "an interrupted run is not archived")
shutil.move(str(out), str(work / "out_gone"))
(out / "full_quick").mkdir(parents=True)
shutil.copytree(work / "out_gone" / "full_quick" / "2d_A4", out / "full_quick" / "2d_A4")
pr.SAVED.clear()
rc = pr.main(["--report-only", "--stiffness", "--out-dir", str(out), "--docs-dir", str(docs)])
again = (docs / "paper-comparison.md").read_text()
check(rc == 0 and again == page, "the comparison page from the archive alone is the same page")
shutil.rmtree(out)
shutil.move(str(work / "out_gone"), str(out))
pr.SAVED.clear()
pr.main(["--report-only", "--stiffness", "--out-dir", str(out), "--docs-dir", str(docs)])
saved = {s["name"]: s for s in pr.SAVED}

# the comparison page's run list (what --jobs runs): every quick deck, its companions and
# references once, each in its own folder, the two-way 3D ones first
runs = pr.quick_runs(stems, "", "", (15.0, "6.5e6,1e9"))
outs = [str(r[1].relative_to(pr.OUT)) for r in runs]
check(len(outs) == len(set(outs)) == 18 + 4 + 6 + 4 + 2 + 2,
      f"the quick runs: 18 decks, 4 finding-4 companions, 6 quick and 4 steady references, 2 "
      f"wall swaps and 2 stiffness runs, each once: {len(outs)}")
check(outs[0].startswith("quick/3d_D") or outs[0].startswith("quick_ref/3d_D"),
      f"the two-way 3D runs first: {outs[:3]}")
check("steady_ref/3d_A" in outs and "quick_f4/2d_A3" in outs and "quick_walls/3d_D1_freeze" in outs,
      "the companions are in the list")


def legend_of(name, axes=0):
    return " | ".join(saved.get(name, {}).get("axes", [{}] * (axes + 1))[axes].get("legend", []))


full = legend_of("fig7_ntot_full.png")
check("2D A.4" in full and "2D C.4" in full, f"full-length N̄_tot legend names A.4 and C.4: {full}")
for k, s in enumerate("ABC"):
    leg = legend_of("fig7_ntot_2d.png", k)
    check(all(f"2D {s}.{i}" in leg for i in "1234"), f"Fig. 7 axes {k} legend names 2D {s}.1–4: {leg}")
    leg = legend_of("fig8_profiles_2d.png", k)
    check(all(f"2D {s}.{i}" in leg for i in "1234"), f"Fig. 8 axes {k} legend names 2D {s}.1–4: {leg}")
leg = legend_of("fig10_profiles_3d.png")
check(all(f"3D A.{i}" in leg for i in "1234"), f"Fig. 10 legend names 3D A.1–4: {leg}")
for name in ("fig15_fluid_profile.png", "fig16_pressure.png"):
    leg = legend_of(name)
    check("3D D.1" in leg and "3D D.2" in leg, f"{name} legend names D.1 and D.2: {leg}")


# --- the check itself refuses what reached docs/ once
def refused(build, cases, what):
    fig, ax = pr.plt.subplots(1, 2)
    build(ax)
    try:
        pr.check_figure(fig, what, cases)
        check(False, f"check_figure refuses {what}")
    except pr.EmptyFigureError as e:
        print(f"refused as it should ({what}): {e}")
    pr.plt.close(fig)


def good_line(a, stem="2d_A4"):
    a.plot([0, 1], [1, 2], label=pr.case_label(stem))
    a.legend()


refused(lambda ax: good_line(ax[0]), ["2d_A4"], "an empty second axes")
refused(lambda ax: [good_line(ax[0]), ax[1].axhline(1, gid=pr.REFERENCE)], ["2d_A4"],
        "an axes with only a guide line")
refused(lambda ax: [good_line(ax[0]), ax[1].plot([0, 1], [math.nan, math.nan], label="2D A.1"),
                    ax[1].legend()], ["2d_A4", "2d_A1"], "an axes whose line is all NaN")
refused(lambda ax: [good_line(ax[0]), ax[1].plot([0, 1], [1, 2], label="φ = 15000"),
                    ax[1].legend()], ["2d_A4", "2d_C4"], "a legend that names no case")
refused(lambda ax: [good_line(ax[0]), good_line(ax[1], "2d_C4")], ["2d_A4", "2d_C4", "2d_B4"],
        "a case shown nowhere")

bad = work / "old_names" / "2d_A1"
shutil.copytree(out / "quick" / "2d_A1", bad)
text = (bad / "profiles.csv").read_text().split("\n", 1)
(bad / "profiles.csv").write_text(text[0].replace("_W", "_w").replace("_U", "_u") + "\n" + text[1])
try:
    pr.fig_profiles({"2d_A1": pr.Run(bad, "2d_A1")}, [("Re = 0.75", ["2d_A1"])], "old_names.png",
                    work / "old_names", "y / H")
    check(False, "a profiles.csv with y_over_w / *_over_u (the old lookup) is refused")
except pr.EmptyFigureError as e:
    print(f"refused as it should (old column names): {e}")
check(not (docs / "paper" / "old_names.png").exists(), "the refused figure is not written")



# --- seed ensembles (--seeds N --report-only): docs/paper-seeds.md from a synthetic tree whose
# trends are known, so each verdict can be asserted: sizes and frozen counts grow with φ and Re,
# C.4 clogs and seals its inlet in every seed and no other case does; a second tree where every
# case is alike must read "does not hold".
def synthetic_seed_run(d, stem, seed, q, frozen, clog_t2d=None, ref=False):
    d.mkdir(parents=True)
    W, Uc = pr.H, pr.U[pr.letter(stem)]
    T = (116.0 if pr.letter(stem) == "A" else 235.0) * W / Uc
    t = np.linspace(0, T, 400)
    td = t * Uc / W
    rng = np.random.default_rng(seed)
    n = 612.6 * (1 - np.exp(-td / 12.0)) + rng.normal(0, 3, len(t))
    wall = np.full_like(t, 0.1 * frozen)
    inj = 928.0 * t
    delays = np.zeros_like(t)
    if clog_t2d is not None:
        after = td >= clog_t2d
        n = np.where(after, 205.0 + seed, n)
        wall = np.where(after, n, wall)
        inj = np.where(after, 928.0 * clog_t2d * W / Uc, inj)
        delays = np.where(after, 1000.0 * (td - clog_t2d), 0.0)
    groups = ["particles", "particles_injection", "analysis"]
    h = cc.series_columns(groups)
    write_csv(d / "series.csv", h,
              table(h, step=np.arange(len(t)), time=t, particles_n=n, analysis_n_tot=n,
                    particles_frozen=np.minimum(td, 1.0) * frozen, particles_injected=inj,
                    particles_inject_delays=delays))
    h = cc.columns("aggregates.csv")
    write_csv(d / "aggregates.csv", h, table(h, time=t, n_tot=n, wall_particles=wall))
    if not ref:
        h = cc.columns("crossings.csv")
        rows = []
        for p, x in enumerate([2.0, 4.0, 6.0]):
            sz = np.arange(1, 21)
            c = np.round(1000 * q ** (sz - 1))
            rows += table(h, plane=[p] * 20, x_over_W=[x] * 20, size=sz,
                          size_open=(sz == 20).astype(float), count=c, particles=c * sz)
        write_csv(d / "crossings.csv", h, rows)
    rj = {"status": "completed", "timings": {"wall_s": 60.0}, "results": {}}
    if seed == 2:  # a run that names its build (the others predate versions.build)
        rj["versions"] = {"build": "abc123def456"}
    (d / "run.json").write_text(json.dumps(rj))


def seed_tree(root, flat):
    for stem in ("2d_A1", "2d_A4", "2d_C1", "2d_C4"):
        ip, ire = "14".index(stem[-1]), "AC".index(stem[3])
        for k in (1, 2, 3):
            q = 0.3 + 0.004 * k + (0 if flat else 0.2 * ip + 0.1 * ire)
            synthetic_seed_run(root / "seeds" / "full" / stem / f"s{k}", stem, k, q,
                               frozen=(100 + k if flat else 5 + 40 * ip + k),
                               clog_t2d=(150.0 + 5 * k if stem == "2d_C4" and not flat else None))
    for fam in ("2d_A", "2d_C"):
        for k in (1, 2, 3):
            synthetic_seed_run(root / "seeds" / "ref" / fam / f"s{k}", fam + "1", k, 0, 0, ref=True)
    if not flat:
        # the sensitivities: SJKR aggregates more than full JKR (q + 0.1), uniform injection
        # as full JKR, the soft full-length reading of A.1 less than its seed ensemble
        for key, dq, stems in (("jkr", 0, "14"), ("sjkr", 0.1, "14"), ("uniform", 0, "14"),
                               ("soft", -0.1, "1")):
            for k in stems:
                for j in (1, 2, 3):
                    q = 0.3 + 0.004 * j + 0.2 * "14".index(k) + dq
                    synthetic_seed_run(root / "seeds" / "sens" / key / f"2d_A{k}" / f"s{j}",
                                       f"2d_A{k}", j, q, frozen=5 + j)


lbdem = sys.argv[3] if len(sys.argv) > 3 else "lbdem-not-given"
for flat in (False, True):
    root = work / ("seeds_flat" if flat else "seeds")
    seed_tree(root / "out", flat)
    pr.SAVED.clear()
    rc = pr.main(["--seeds", "3", "--report-only", "--out-dir", str(root / "out"),
                  "--docs-dir", str(root / "docs"), "--lbdem", lbdem])
    check(rc == 0, f"paper_report --seeds exit {rc}")
    page = (root / "docs" / "paper-seeds.md").read_text()
    saved = {x["name"]: x for x in pr.SAVED}
    for name in ("seeds_full_classes.png", "seeds_full_ntot.png", "seeds_reference.png"):
        check(name in saved and (root / "docs" / "paper" / name).is_file(),
              f"seeds ({'flat' if flat else 'trend'}): {name} checked and written")
        check(f"paper/{name}" in page, f"the seeds page shows {name}")
    check("| abc123def456, before build ids ×2 |" in page,
          "the Runs table names the builds of each case's runs")
    want = "does not hold" if flat else "holds"
    check(f"number-weighted **{want}**" in page, f"seeds finding 1 reads {want}")
    check(f"frozen **{want}**" in page, f"seeds finding 2 reads {want}")
    if not flat:
        check('"C.4 clogs (and the others do not)": **holds**' in page, "seeds finding 3 reads holds")
        check('still rises at the end" (the slope' in page and "): **does not hold**." in page,
              "C.4's falling N̄_tot after the seal is not 'still rising'")
        check("| 2D C.4 | " in page and "3 of 3 | " in page, "C.4's clogged and sealed seeds counted")
    if flat:  # no sensitivity runs in this tree: the section says so
        check("## The model's sensitivities (2D, Re = 0.75)\n\nNot run with the archive's build "
              "yet" in page, "the page says the sensitivities are not run yet")
    if not flat:
        sens = page[page.index("## The model's sensitivities"):page.index("## Figures")]
        for want in ("| full JKR (the default) | quick | 2D A.1 (φ = 15) | 3 |",
                     "| SJKR, LIGGGHTS's cohesion (k of the same largest pull) | quick | 2D A.4 "
                     "(φ = 15000) | 3 |", "| uniform injection (cross-stream positions uniform, "
                     "not ∝ u_x) | quick | 2D A.1 (φ = 15) | 3 |",
                     "| the paper's E* (the seed ensemble, full length) | full | 2D A.1 (φ = 15) | 3 |",
                     "| E*/100 = 6.5·10⁴ Pa (full length) | full | 2D A.1 (φ = 15) | 3 |"):
            check(want in sens, f"the sensitivity table has the row {want!r}")
        check("| 2D A.2 (φ = 150)" not in sens, "a reading not run has no row")

        def contrast(label):
            ln = [x for x in sens.splitlines() if x.startswith(f"- {label} at φ = 15:")]
            if not ln:
                return math.nan, math.nan, math.nan
            d, lo, hi = re.match(r".*mean size (\S+) \[(\S+), (\S+)\]", ln[0]).groups()
            return float(d), float(lo), float(hi)
        d, lo, hi = contrast("SJKR, LIGGGHTS's cohesion (k of the same largest pull) against "
                             "full JKR (the default)")
        check(lo > 0 and lo < d < hi, f"SJKR against JKR: an increase whose interval excludes 0 "
              f"({d} [{lo}, {hi}])")
        d, lo, hi = contrast("uniform injection (cross-stream positions uniform, not ∝ u_x) "
                             "against full JKR (the default)")
        check(lo < 0 < hi, f"uniform against flux injection alike: 0 in [{lo}, {hi}]")
        d, lo, hi = contrast("E*/100 = 6.5·10⁴ Pa (full length) against the paper's E* (the "
                             "seed ensemble, full length)")
        check(hi < 0, f"the soft reading against the seed ensemble: a decrease ({d} [{lo}, {hi}])")
    if lbdem != "lbdem-not-given":
        check("| 2d_A | 612.6 |" in page, "the flux balance of lbdem check beside the reference")
    m = [ln for ln in page.splitlines() if ln.startswith("| 2d_A |")]
    ref = float(m[0].split("|")[4].split("±")[0]) if m else math.nan
    check(abs(ref - 612.6) < 3, f"the steady reference count read after the filling: {ref}")
    if not flat:
        # The run archive: every completed run's run.json and tables under docs/paper/seed_runs/,
        # and the page made again from the archive alone (out/ gone) is the same page.
        arch = root / "docs" / "paper" / "seed_runs"
        a1 = arch / "full" / "2d_A4" / "s1"
        check((a1 / "run.json").is_file() and (a1 / "series.csv.gz").is_file()
              and (a1 / "aggregates.csv.gz").is_file() and (a1 / "crossings.csv.gz").is_file(),
              "a completed run is archived (run.json and its tables, gzipped)")
        check((arch / "ref" / "2d_C" / "s3" / "aggregates.csv.gz").is_file(),
              "the references are archived too")
        orig = pr.read_csv(root / "out" / "seeds" / "full" / "2d_A4" / "s1" / "aggregates.csv")
        back = pr.read_csv(a1 / "aggregates.csv")  # read through its .gz
        check(np.array_equal(orig[pr.A_NTOT], back[pr.A_NTOT])
              and np.array_equal(orig[pr.A_TIME], back[pr.A_TIME])
              and set(back) == {pr.A_TIME, pr.A_NTOT, pr.A_WALL},
              "the archive keeps every row of the columns the statistics read, and only those")
        check(pr.archive_runs(root / "out" / "seeds", arch) == 0,
              "archiving again adds nothing (the same run.json)")
        # an interrupted run in out/ is counted, not archived
        st = root / "out" / "seeds" / "full" / "2d_A1" / "s4"
        st.mkdir(parents=True)
        (st / "run.json").write_text(json.dumps({"status": "interrupted"}))
        shutil.move(str(root / "out"), str(root / "out_gone"))
        (root / "out" / "seeds" / "full" / "2d_A1").mkdir(parents=True)
        shutil.move(str(root / "out_gone" / "seeds" / "full" / "2d_A1" / "s4"),
                    str(root / "out" / "seeds" / "full" / "2d_A1" / "s4"))
        rc = pr.main(["--seeds", "3", "--report-only", "--out-dir", str(root / "out"),
                      "--docs-dir", str(root / "docs"), "--lbdem", lbdem])
        again = (root / "docs" / "paper-seeds.md").read_text()
        check(rc == 0 and not (arch / "full" / "2d_A1" / "s4").exists(),
              "an interrupted run is not archived")
        check("| 2D A.1 | 3 of 4 | " in again, "the interrupted run counts among the seeds started")
        check(again.replace("| 2D A.1 | 3 of 4 | ", "| 2D A.1 | 3 of 3 | ") == page,
              "the page from the archive alone is the page from the runs")

# --seeds with a count per case (--full CASE:N,...; ref:<family>:N for the references): the run
# list has each case's seeds and references once, the φ = 15 cases first
counts = pr.seed_counts("2d_A1:3,2d_A4,2d_C4:2,ref:2d_A:2", 5)
check(counts == {"2d_A1": 3, "2d_A4": 5, "2d_C4": 2, "ref:2d_A": 2}, f"seed counts {counts}")
sr = [str(r[1].relative_to(work)) for r in pr.seed_runs(counts, 5, 0, work)]
check(sorted(sr) == sorted([f"full/2d_A1/s{k}" for k in (1, 2, 3)]
                           + [f"full/2d_A4/s{k}" for k in range(1, 6)]
                           + [f"full/2d_C4/s{k}" for k in (1, 2)]
                           + ["ref/2d_A/s1", "ref/2d_A/s2", "ref/2d_C/s1", "ref/2d_C/s2",
                              "ref/2d_C/s3", "ref/2d_C/s4", "ref/2d_C/s5"]),
      f"the seed runs of the counts: {sr}")
check(sr[0].startswith("full/2d_A1"), f"the longest (φ = 15) first: {sr[:2]}")

# --reuse on a machine without out/: the archive is what was run
arch_t = work / "arch_reuse"
(arch_t / "full" / "2d_A1" / "s1").mkdir(parents=True)
(arch_t / "full" / "2d_A1" / "s1" / "run.json").write_text(json.dumps({"status": "completed"}))
(arch_t / "full" / "2d_A1" / "s2").mkdir(parents=True)
(arch_t / "full" / "2d_A1" / "s2" / "run.json").write_text(json.dumps({"status": "interrupted"}))
todo = pr.not_archived(pr.seed_runs({"2d_A1": 3}, 3, 0, work / "o"), work / "o", arch_t)
check([str(r[1].relative_to(work / "o")) for r in todo if "/full/" in str(r[1])]
      == ["full/2d_A1/s2", "full/2d_A1/s3"], f"only the runs the archive lacks: {todo}")

# --reuse across sessions: a completed run is kept, an interrupted one with its checkpoint goes
# on from it in its own folder, anything else starts again (a stand-in binary records its
# command line).
fake = work / "fake_lbdem"
fake.write_text('#!/bin/sh\necho "$@" >> "$(dirname "$0")/calls.txt"\n')
fake.chmod(0o755)
cases = {"done": ("completed", True), "stopped": ("interrupted", True),
         "stopped_no_ck": ("interrupted", False), "failed": ("failed: NaN", True), "new": None}
for name, st in cases.items():
    d = work / "reuse" / name
    d.mkdir(parents=True)
    if st:
        (d / "run.json").write_text(json.dumps({"status": st[0]}))
        if st[1]:
            (d / "checkpoint.h5").write_text("")
    pr.run_case(fake, Path("deck.toml"), d, ["a.b=1"], 1, reuse=True)
calls = (work / "calls.txt").read_text().splitlines()
by = {name: [c for c in calls if f"/reuse/{name} " in c] for name in cases}
check(by["done"] == [], "a completed run is not run again")
check(len(by["stopped"]) == 1 and f"--restart {work}/reuse/stopped/checkpoint.h5" in by["stopped"][0]
      and "--set a.b=1" in by["stopped"][0], f"an interrupted run continues: {by['stopped']}")
for name in ("stopped_no_ck", "failed", "new"):
    check(len(by[name]) == 1 and "--restart" not in by[name][0], f"{name} runs from the start")

print(f"test_paper_report: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
