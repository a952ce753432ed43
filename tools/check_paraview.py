"""Open a run's output in ParaView (headless) and check what ParaView sees.

    xvfb-run -a pvbatch tools/check_paraview.py OUTDIR [--expect velocity,pressure] [--png out.png]

OUTDIR is a run folder (its run.pvd is read) or a .pvd file. The collection is opened with
ParaView's PVDReader, the pipeline is updated at every time step, and the script prints the
number of time steps, per part (fluid = the .vti datasets, particles = the .vtp datasets) the
number of points and cells, and every point-data array with its range over all steps (vectors:
magnitude and components). With --png, the last step is rendered: the fluid coloured by
velocity magnitude with velocity arrows (2D) or the wet nodes of a 3D grid, the particles as
spheres of their radius, next to a plot of the fluid velocity along a line across y at mid x
and mid z (the channel/pipe profile).

Exit status 0 when all is well, 1 when run.pvd or a file it lists is missing, ParaView finds
no time step or a different number of steps than run.pvd lists, gives fewer parts than run.pvd
lists at a step, delivers fewer points than a file's XML header declares (an unreadable file),
an --expect array is absent at a step, an array holds NaN or Inf, or the screenshot fails; 2 on
a usage error or when ParaView's Python modules cannot be found. The checks (not --png) also
run under plain /usr/bin/python3.

ParaView's Python package (Debian: python3-paraview) conflicts with python3-vtk9, which lbdem's
tools need. Unpack it aside instead of installing it:
    apt-get download python3-paraview && dpkg-deb -x python3-paraview_*.deb /opt/paraview-python
This script finds it there, or in the folder named by $LBDEM_PARAVIEW_PYTHON (the folder that
holds paraview/simple.py), or on pvbatch's own path.
"""

import argparse
import importlib.util
import math
import os
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

PARAVIEW_PYTHON_DIRS = [os.environ.get("LBDEM_PARAVIEW_PYTHON", ""),
                        "/opt/paraview-python/usr/lib/python3/dist-packages"]


class ToolError(Exception):
    pass


def import_paraview():
    """Import paraview.simple, putting an unpacked python3-paraview first on sys.path if the
    interpreter does not have one (its vtkmodules must shadow python3-vtk9's)."""
    if importlib.util.find_spec("paraview") is None:
        for folder in PARAVIEW_PYTHON_DIRS:
            if folder and (Path(folder) / "paraview" / "simple.py").exists():
                sys.path.insert(0, folder)
                break
        else:
            raise ToolError(
                "ParaView's Python modules (paraview.simple) not found: run this with pvbatch, "
                "and unpack python3-paraview into /opt/paraview-python (apt-get download "
                "python3-paraview && dpkg-deb -x python3-paraview_*.deb /opt/paraview-python) "
                "or point $LBDEM_PARAVIEW_PYTHON at the folder holding paraview/simple.py")
    import paraview.simple as pvs
    return pvs


def read_pvd(pvd):
    """Return [(time, part, file path)] as run.pvd lists them."""
    try:
        root = ET.parse(pvd).getroot()
    except (OSError, ET.ParseError) as exc:
        raise ToolError(f"{pvd}: cannot be read ({exc})") from exc
    entries = []
    for ds in root.iter("DataSet"):
        entries.append((float(ds.get("timestep", "0")), ds.get("part", "0"),
                        pvd.parent / ds.get("file", "")))
    return entries


def declared_points(path):
    """Number of points a .vti/.vtp file declares in its XML header (None if unknown): the
    count ParaView must deliver, so that a file it fails to read is caught."""
    import re
    try:
        with open(path, "rb") as f:
            head = f.read(4096).decode("latin-1")
    except OSError:
        return None
    m = re.search(r'<Piece[^>]*NumberOfPoints="(\d+)"', head)
    if m:
        return int(m.group(1))
    m = re.search(r'<Piece[^>]*Extent="([-\d ]+)"', head)
    if m:
        e = [int(v) for v in m.group(1).split()]
        return (e[1] - e[0] + 1) * (e[3] - e[2] + 1) * (e[5] - e[4] + 1)
    return None


def leaves(data, path="Root"):
    """(block path, dataset or None) of every leaf of a composite dataset, in block order."""
    if data is None:
        return [(path, None)]
    if data.IsA("vtkMultiBlockDataSet"):
        out = []
        for i in range(data.GetNumberOfBlocks()):
            name = data.GetMetaData(i).Get(data.NAME()) if data.HasMetaData(i) else None
            out += leaves(data.GetBlock(i), f"{path}/{name or f'Block{i}'}")
        return out
    return [(path, data)]


def part_name(dataset):
    return {"vtkImageData": "fluid", "vtkPolyData": "particles"}.get(
        dataset.GetClassName(), dataset.GetClassName())


class ArrayStats:
    """Range (and NaN/Inf count) of one point array over all steps."""

    def __init__(self, components):
        self.components = components
        self.lo = [math.inf] * (components + 1)  # components..., magnitude
        self.hi = [-math.inf] * (components + 1)
        self.bad = 0
        self.first_bad_time = None

    def add(self, values, time):
        import numpy as np
        values = values.reshape(len(values), -1)
        finite = np.isfinite(values).all(axis=1)
        nbad = int((~finite).sum())
        if nbad and self.first_bad_time is None:
            self.first_bad_time = time
        self.bad += nbad
        good = values[finite]
        if len(good) == 0:
            return
        columns = [good[:, c] for c in range(good.shape[1])]
        columns.append(np.sqrt((good * good).sum(axis=1)))
        for c, col in enumerate(columns):
            self.lo[c] = min(self.lo[c], float(col.min()))
            self.hi[c] = max(self.hi[c], float(col.max()))

    def text(self):
        if self.lo[0] > self.hi[0]:
            return "no finite values"
        if self.components == 1:
            return f"[{self.lo[0]:.6g}, {self.hi[0]:.6g}]"
        comps = " ".join(f"{'xyzw'[c] if c < 4 else c}=[{self.lo[c]:.4g}, {self.hi[c]:.4g}]"
                         for c in range(self.components))
        return f"|.|=[{self.lo[-1]:.6g}, {self.hi[-1]:.6g}]  {comps}"


def check(args, pvs):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from paraview import servermanager

    target = Path(args.outdir)
    pvd = target if target.suffix == ".pvd" else target / "run.pvd"
    if not pvd.exists():
        raise ToolError(f"{pvd}: missing")
    problems = []
    entries = read_pvd(pvd)
    for _, _, f in entries:
        if not f.exists():
            problems.append(f"{f.name}: listed in run.pvd but missing")
    pvd_times = sorted({t for t, _, _ in entries})
    parts_at = {t: sum(1 for e in entries if e[0] == t) for t in pvd_times}
    declared = {}  # (time, ".vti"|".vtp") -> points the files declare
    for t, _, f in entries:
        n = declared_points(f) if f.exists() else None
        if n is not None:
            declared[(t, f.suffix)] = declared.get((t, f.suffix), 0) + n

    print(f"{servermanager.vtkSMProxyManager.GetParaViewSourceVersion()}: {pvd}")
    reader = pvs.PVDReader(FileName=str(pvd))
    times = reader.TimestepValues
    if isinstance(times, (int, float)):
        times = [float(times)]
    times = list(times or [])
    if not times and len(pvd_times) == 1:
        times = pvd_times  # a single-step collection: ParaView may report no time values
    print(f"time steps: {len(times)}" +
          (f" (t = {times[0]:.6g} .. {times[-1]:.6g} s)" if times else "") +
          f"; run.pvd lists {len(pvd_times)} times, {len(entries)} datasets")
    if not times:
        problems.append("ParaView sees zero time steps")
    elif len(times) != len(pvd_times):
        problems.append(f"ParaView sees {len(times)} time steps, run.pvd lists {len(pvd_times)}")

    expect = [a for a in (args.expect or "").split(",") if a]
    stats = {}    # part -> {array: ArrayStats}
    counts = {}   # part -> set of (points, cells)
    info = {}     # part -> description of the grid
    blocks = {}   # part -> block path (for rendering)
    for step, t in enumerate(times):
        reader.UpdatePipeline(t)
        data = servermanager.Fetch(reader)
        found = leaves(data)
        line = []
        names_here = set()
        delivered = {}
        for path, ds in found:
            if ds is None:
                problems.append(f"t={t:.6g}: block {path} empty (file unreadable?)")
                continue
            part = part_name(ds)
            blocks.setdefault(part, path)
            npts, ncells = ds.GetNumberOfPoints(), ds.GetNumberOfCells()
            counts.setdefault(part, set()).add((npts, ncells))
            suffix = {"vtkImageData": ".vti", "vtkPolyData": ".vtp"}.get(ds.GetClassName())
            delivered[suffix] = delivered.get(suffix, 0) + npts
            if npts == 0 and ds.IsA("vtkImageData"):
                problems.append(f"t={t:.6g}: {part} grid {path} has no points (file unreadable?)")
            line.append(f"{part} {npts} points {ncells} cells")
            if ds.IsA("vtkImageData") and part not in info:
                dims = "x".join(str(d) for d in ds.GetDimensions())
                info[part] = (f"{ds.GetClassName()}, {dims} nodes, spacing "
                              f"{ds.GetSpacing()[0]:.6g}, origin " +
                              ", ".join(f"{o:.6g}" for o in ds.GetOrigin()))
            elif part not in info:
                info[part] = ds.GetClassName()
            pd = ds.GetPointData()
            for i in range(pd.GetNumberOfArrays()):
                arr = pd.GetArray(i)
                if arr is None:
                    continue
                name = arr.GetName()
                names_here.add(name)
                s = stats.setdefault(part, {}).setdefault(
                    name, ArrayStats(arr.GetNumberOfComponents()))
                if arr.GetNumberOfTuples():
                    s.add(vtk_to_numpy(arr), t)
        if t in parts_at and len(found) != parts_at[t]:
            problems.append(f"t={t:.6g}: ParaView gives {len(found)} parts, run.pvd lists "
                            f"{parts_at[t]}")
        for (dt, suffix), n in declared.items():
            if dt == t and delivered.get(suffix, 0) != n:
                problems.append(f"t={t:.6g}: the {suffix} files declare {n} points, ParaView "
                                f"delivers {delivered.get(suffix, 0)} (file unreadable?)")
        for name in expect:
            if name not in names_here:
                problems.append(f"t={t:.6g}: array '{name}' missing")
        print(f"  step {step} t={t:.6g}: " + "; ".join(line))

    for part in sorted(stats):
        sizes = counts[part]
        size_text = (f"{next(iter(sizes))[0]} points, {next(iter(sizes))[1]} cells at every step"
                     if len(sizes) == 1 else
                     "points " + ", ".join(str(p) for p in sorted({s[0] for s in sizes})))
        print(f"part {part} ({blocks[part]}; {info[part]}): {size_text}")
        width = max(len(n) for n in stats[part])
        for name, s in sorted(stats[part].items()):
            bad = f"  NaN/Inf: {s.bad} (first at t={s.first_bad_time:.6g})" if s.bad else ""
            print(f"  {name:<{width}} {s.components}  {s.text()}{bad}")
            if s.bad:
                problems.append(f"{part}.{name}: {s.bad} NaN/Inf values (first at "
                                f"t={s.first_bad_time:.6g})")
    for part, sizes in counts.items():
        if all(p == 0 for p, _ in sizes):
            print(f"note: part {part} has no points at any step")

    if args.png and times:
        try:
            render(args, pvs, reader, blocks, stats, times[-1])
        except Exception as exc:  # report a rendering failure as one, not as a traceback
            problems.append(f"screenshot failed: {type(exc).__name__}: {exc}")
    return problems


def extract(pvs, reader, path):
    """The part at block `path` (ExtractBlock crashes ParaView 5.11 on a non-composite input,
    which is what a one-part run.pvd gives)."""
    if path == "Root":
        return reader
    return pvs.ExtractBlock(Input=reader, Selectors=[path])


def render(args, pvs, reader, blocks, stats, t):
    """Screenshot of the last step: the scene next to a velocity profile plot."""
    from paraview import servermanager
    scene = pvs.CreateView("RenderView")
    scene.ViewTime = t
    scene.OrientationAxesVisibility = 1
    scene.Background = [1.0, 1.0, 1.0]
    scene.UseColorPaletteForBackground = 0
    is_3d = False
    fluid = None
    if "fluid" in blocks:
        fluid = extract(pvs, reader, blocks["fluid"])
        fluid.UpdatePipeline(t)
        bounds = fluid.GetDataInformation().GetBounds()
        grid = [d for _, d in leaves(servermanager.Fetch(fluid)) if d is not None][0]
        dx, ny = grid.GetSpacing()[0], grid.GetDimensions()[1]
        is_3d = bounds[5] > bounds[4]
        shown = fluid
        if is_3d and "solid" in stats["fluid"]:
            shown = pvs.Threshold(Input=fluid, Scalars=["POINTS", "solid"],
                                  LowerThreshold=-0.5, UpperThreshold=0.5,
                                  ThresholdMethod="Between")
        disp = pvs.Show(shown, scene)
        disp.Representation = "Surface"
        if "velocity" in stats["fluid"]:
            pvs.ColorBy(disp, ("POINTS", "velocity", "Magnitude"))
            disp.RescaleTransferFunctionToDataRange(False, True)
            disp.SetScalarBarVisibility(scene, True)
            bar = pvs.GetScalarBar(pvs.GetColorTransferFunction("velocity"), scene)
            bar.Title = "|velocity| (m/s)"
            bar.ComponentTitle = ""
            bar.TitleColor = bar.LabelColor = [0.0, 0.0, 0.0]
            if not is_3d:  # arrows: the profile's shape at a glance
                umax = stats["fluid"]["velocity"].hi[-1]
                glyph = pvs.Glyph(Input=fluid, GlyphType="Arrow")
                glyph.OrientationArray = ["POINTS", "velocity"]
                glyph.ScaleArray = ["POINTS", "velocity"]
                glyph.ScaleFactor = 0.9 * dx / umax if umax > 0 else 1.0
                glyph.GlyphMode = "All Points"
                gdisp = pvs.Show(glyph, scene)
                gdisp.ColorArrayName = [None, ""]
                gdisp.AmbientColor = gdisp.DiffuseColor = [0.0, 0.0, 0.0]
    if "particles" in blocks:
        parts = extract(pvs, reader, blocks["particles"])
        parts.UpdatePipeline(t)
        pb = parts.GetDataInformation().GetBounds()
        is_3d = is_3d or pb[5] > pb[4]
        pdisp = pvs.Show(parts, scene)
        if fluid is not None and not is_3d:  # lift the spheres off the fluid plane z = 0
            pdisp.Position = [0.0, 0.0, 4.0 * stats["particles"].get("radius").hi[0]
                              if "radius" in stats["particles"] else dx]
        pdisp.Representation = "Point Gaussian"
        pdisp.ShaderPreset = "Sphere"
        if "radius" in stats["particles"]:
            pdisp.ScaleByArray = 1
            pdisp.SetScaleArray = ["POINTS", "radius"]
            pdisp.UseScaleFunction = 0
            pdisp.GaussianRadius = 1.0
        if fluid is None and "velocity" in stats["particles"]:
            pvs.ColorBy(pdisp, ("POINTS", "velocity", "Magnitude"))
            pdisp.SetScalarBarVisibility(scene, True)
            bar = pvs.GetScalarBar(pvs.GetColorTransferFunction("velocity"), scene)
            bar.Title = "particle |velocity| (m/s)"
            bar.ComponentTitle = ""
            bar.TitleColor = bar.LabelColor = [0.0, 0.0, 0.0]
        else:
            pdisp.ColorArrayName = [None, ""]
            pdisp.AmbientColor = pdisp.DiffuseColor = [0.85, 0.85, 0.85]
        odisp = pvs.Show(pvs.Outline(Input=parts), scene)
        odisp.AmbientColor = odisp.DiffuseColor = [0.0, 0.0, 0.0]
    scene.ResetCamera()
    if is_3d:
        scene.CameraPosition = [1.0, -1.2, 0.9]
        scene.CameraFocalPoint = [0.0, 0.0, 0.0]
        scene.CameraViewUp = [0.0, 0.0, 1.0]
        scene.ResetCamera()
    else:
        scene.InteractionMode = "2D"
        scene.CameraParallelProjection = 1
        scene.ResetCamera()

    layout = pvs.CreateLayout("check")
    views = [scene]
    if fluid is not None and "velocity" in stats["fluid"]:
        b = bounds
        mid_x, mid_z = 0.5 * (b[0] + b[1]), 0.5 * (b[4] + b[5])
        line = pvs.PlotOverLine(Input=fluid, Point1=[mid_x, b[2], mid_z],
                                Point2=[mid_x, b[3], mid_z],
                                Resolution=max(ny - 1, 1))  # samples at the nodes
        chart = pvs.CreateView("XYChartView")
        chart.ViewTime = t
        chart.ChartTitle = f"velocity along y at x = {mid_x:.4g}, z = {mid_z:.4g} (t = {t:.4g} s)"
        chart.LeftAxisTitle = "u (m/s)"
        chart.BottomAxisTitle = "arc length along y (m)"
        cdisp = pvs.Show(line, chart)
        cdisp.UseIndexForXAxis = 0
        cdisp.XArrayName = "arc_length"
        cdisp.SeriesVisibility = ["velocity_X"]
        cdisp.SeriesMarkerStyle = ["velocity_X", "4"]  # circles at the sampled nodes
        cdisp.SeriesMarkerSize = ["velocity_X", "8"]
        views.append(chart)
    layout.AssignView(0, scene)
    if len(views) > 1:
        layout.SplitHorizontal(0, 0.55)
        layout.AssignView(2, views[1])
    layout.SetSize(1400, 600)
    pvs.SaveScreenshot(str(args.png), layout, ImageResolution=[1400, 600])
    print(f"screenshot: {args.png} (t = {t:.6g} s)")
    for view in views:  # release the GL contexts now, not during interpreter teardown
        pvs.Delete(view)
    pvs.RemoveLayout(layout)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("outdir", help="run folder (holding run.pvd) or a .pvd file")
    parser.add_argument("--expect", help="comma-separated point arrays that must be present "
                        "(in some part) at every step, e.g. velocity,pressure")
    parser.add_argument("--png", type=Path, help="save a screenshot of the last step here")
    args = parser.parse_args()
    try:
        pvs = import_paraview()
    except ToolError as exc:
        print(f"check_paraview: {exc}", file=sys.stderr)
        return 2
    try:
        problems = check(args, pvs)
    except ToolError as exc:
        problems = [str(exc)]
    if problems:
        for p in problems:
            print(f"FAIL: {p}")
        print(f"PARAVIEW FAIL ({len(problems)} problems)")
        return 1
    print("PARAVIEW OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())
