#!/usr/bin/python3
"""Check a run's VTK output: open run.pvd and every file it lists with VTK's own readers,
print dimensions / point counts and the range of every array, and fail on problems.

    tools/check_vtk.py OUTDIR            # OUTDIR/run.pvd and all its files
    tools/check_vtk.py OUTDIR --last 2   # only the last two time steps
    tools/check_vtk.py frame.vti         # one file

Exit status 1 when run.pvd or a listed file is missing or unreadable, or an array holds
NaN or Inf. Run with /usr/bin/python3 (python3-vtk9, numpy).
"""

import argparse
import sys
import xml.etree.ElementTree as ET
from pathlib import Path


class ToolError(Exception):
    pass


def reader_for(path):
    from vtkmodules.vtkIOXML import (vtkXMLImageDataReader, vtkXMLPolyDataReader,
                                     vtkXMLRectilinearGridReader, vtkXMLStructuredGridReader,
                                     vtkXMLUnstructuredGridReader)
    readers = {".vti": vtkXMLImageDataReader, ".vtp": vtkXMLPolyDataReader,
               ".vtu": vtkXMLUnstructuredGridReader, ".vts": vtkXMLStructuredGridReader,
               ".vtr": vtkXMLRectilinearGridReader}
    cls = readers.get(path.suffix)
    if cls is None:
        raise ToolError(f"{path}: no reader for '{path.suffix}' files")
    return cls()


def check_file(path, quiet):
    """Return a list of problems found in one file (empty when it is fine)."""
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy

    if not path.exists():
        if not quiet:
            print(f"{path.name}: MISSING")
        return [f"{path}: file missing"]
    reader = reader_for(path)
    errors = []
    reader.AddObserver("ErrorEvent", lambda obj, ev: errors.append("VTK reader error"))
    reader.SetFileName(str(path))
    reader.Update()
    data = reader.GetOutput()
    if errors or data is None:
        return [f"{path}: cannot be read ({'; '.join(errors) or 'no output'})"]
    problems = []
    if hasattr(data, "GetDimensions"):
        shape = "x".join(str(d) for d in data.GetDimensions())
        desc = f"{shape} nodes, spacing {data.GetSpacing()[0]:.6g}, origin " + \
            ", ".join(f"{o:.6g}" for o in data.GetOrigin())
    else:
        desc = f"{data.GetNumberOfPoints()} points"
    if not quiet:
        print(f"{path.name}: {desc}")
    pd = data.GetPointData()
    if pd.GetNumberOfArrays() == 0 and data.GetNumberOfPoints() > 0:
        problems.append(f"{path}: no point-data arrays")
    points = data.GetPoints() if hasattr(data, "GetPoints") else None
    arrays = [("points", points.GetData())] if points is not None else []
    arrays += [(pd.GetArrayName(i), pd.GetArray(i)) for i in range(pd.GetNumberOfArrays())]
    for name, arr in arrays:
        if arr is None:  # a non-numeric array (strings): nothing to range-check
            continue
        values = vtk_to_numpy(arr)
        ncomp = arr.GetNumberOfComponents()
        bad = int(values.size - np.count_nonzero(np.isfinite(values))) \
            if values.dtype.kind == "f" else 0
        if values.size:
            flat = values.reshape(-1, ncomp) if ncomp > 1 else values.reshape(-1, 1)
            finite = np.where(np.isfinite(flat), flat, np.nan)
            lo, hi = np.nanmin(finite, axis=0), np.nanmax(finite, axis=0)
            rng = "  ".join(f"[{a:.6g}, {b:.6g}]" for a, b in zip(lo, hi))
        else:
            rng = "(empty)"
        if not quiet and name != "points":
            print(f"  {name:<20} {str(values.dtype):<8} {ncomp} comp  {rng}"
                  + (f"  {bad} NON-FINITE" if bad else ""))
        if bad:
            problems.append(f"{path}: array '{name}' holds {bad} NaN/Inf value(s)")
    return problems


def read_pvd(pvd):
    try:
        root = ET.parse(pvd).getroot()
    except FileNotFoundError:
        raise ToolError(f"{pvd} not found")
    except ET.ParseError as e:
        raise ToolError(f"{pvd} is not valid XML: {e}")
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        raise ToolError(f"{pvd} is not a VTK Collection file")
    sets = root.findall("./Collection/DataSet")
    entries = []
    for ds in sets:
        if ds.get("file") is None:
            raise ToolError(f"{pvd}: a DataSet without a file attribute")
        entries.append((float(ds.get("timestep", "0")), int(ds.get("part", "0")), ds.get("file")))
    return entries


def main(argv=None):
    p = argparse.ArgumentParser(description="Check a run's VTK output (run.pvd and files).")
    p.add_argument("target", help="run folder with run.pvd, a .pvd file, or one VTK file")
    p.add_argument("--last", type=int, help="check only the last N time steps")
    p.add_argument("--quiet", action="store_true", help="print only problems and a summary")
    args = p.parse_args(argv)

    target = Path(args.target)
    problems, checked = [], 0
    if target.is_dir() or target.suffix == ".pvd":
        pvd = target / "run.pvd" if target.is_dir() else target
        entries = read_pvd(pvd)
        if not entries:
            raise ToolError(f"{pvd} lists no data sets")
        times = sorted({t for t, _, _ in entries})
        if any(b < a for a, b in zip([t for t, _, _ in entries], [t for t, _, _ in entries][1:])):
            problems.append(f"{pvd}: time steps are not in increasing order")
        if args.last:
            keep = set(times[-args.last:])
            entries = [e for e in entries if e[0] in keep]
        for t, part, name in entries:
            if not args.quiet:
                print(f"t = {t:.9g} s, part {part}: ", end="")
            problems += check_file(pvd.parent / name, args.quiet)
            checked += 1
        print(f"[check_vtk] {pvd}: {len(times)} time step(s), {checked} file(s) checked, "
              f"{len(problems)} problem(s)")
    else:
        problems += check_file(target, args.quiet)
        checked = 1
        print(f"[check_vtk] {target}: {len(problems)} problem(s)")
    for pr in problems:
        print("problem:", pr, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ToolError as e:
        print(f"check_vtk.py: error: {e}", file=sys.stderr)
        sys.exit(1)
