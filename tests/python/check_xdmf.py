#!/usr/bin/env python3
"""Check XDMF descriptions of snapshots: they parse and point at real datasets.

Usage: check_xdmf.py [--paraview] XMF...

For each XMF file: it must parse as XML with an Xdmf/Domain root; every Grid
of particles must have a Polyvertex topology, an XYZ geometry and a Time; every
DataItem must be Format="HDF", refer to FILE:/PATH relative to the XMF's
folder, and name a dataset that exists in that file with exactly the stated
Dimensions and a matching NumberType and Precision; NumberOfElements must be
the file's Header/NumPart_ThisFile[0] and the first dimension of each item;
Time must be the file's Header/Time. A temporal collection's times must
increase.

With --paraview, also opens each XMF with ParaView's XDMF reader and checks
that it reports NumberOfElements points (the last time step for a series).

Exit status: 0 all good; 1 a problem (printed); 77 (printing the reason) when
h5py or numpy, or with --paraview ParaView's Python modules, cannot be imported.
"""
import os
import sys
import xml.etree.ElementTree as ElementTree

from checks import SKIP, require


def check_grid(h5py, np, grid, folder, problems, where):
    topology = grid.find("Topology")
    geometry = grid.find("Geometry")
    time = grid.find("Time")
    if topology is None or topology.get("TopologyType") != "Polyvertex":
        problems.append(f"{where}: no Polyvertex Topology")
        return None
    if geometry is None or geometry.get("GeometryType") != "XYZ":
        problems.append(f"{where}: no XYZ Geometry")
        return None
    if time is None:
        problems.append(f"{where}: no Time")
        return None
    count = int(topology.get("NumberOfElements"))
    files = set()
    items = grid.findall(".//DataItem")
    if not items:
        problems.append(f"{where}: no DataItem")
    for item in items:
        reference = (item.text or "").strip()
        name = f"{where}: DataItem {reference!r}"
        if item.get("Format") != "HDF" or ":" not in reference:
            problems.append(f"{name} is not an HDF reference FILE:/PATH")
            continue
        file_part, dataset_path = reference.split(":", 1)
        path = os.path.join(folder, file_part)
        if not os.path.isfile(path):
            problems.append(f"{name}: file {path} does not exist")
            continue
        files.add(path)
        dims = tuple(int(x) for x in item.get("Dimensions", "").split())
        with h5py.File(path, "r") as f:
            if dataset_path not in f or not isinstance(f[dataset_path], h5py.Dataset):
                problems.append(f"{name}: no dataset {dataset_path} in {path}")
                continue
            dataset = f[dataset_path]
            if dataset.shape != dims:
                problems.append(f"{name}: Dimensions {dims}, the dataset is {dataset.shape}")
            kind = "Int" if np.issubdtype(dataset.dtype, np.integer) else "Float"
            if item.get("NumberType") != kind or int(item.get("Precision")) != dataset.dtype.itemsize:
                problems.append(f"{name}: NumberType {item.get('NumberType')} Precision "
                                f"{item.get('Precision')}, the dataset is {dataset.dtype}")
            if dims and dims[0] != count:
                problems.append(f"{name}: {dims[0]} rows, NumberOfElements is {count}")
            stored_count = int(f["Header"].attrs["NumPart_ThisFile"][0])
            stored_time = float(f["Header"].attrs["Time"][0])
            if stored_count != count:
                problems.append(f"{where}: NumberOfElements {count}, the file holds {stored_count}")
            if float(time.get("Value")) != stored_time:
                problems.append(f"{where}: Time {time.get('Value')}, the file's is {stored_time}")
    if len(files) != 1:
        problems.append(f"{where}: refers to {len(files)} files, expected one")
    return float(time.get("Value")), count, len(items)


def check_file(h5py, np, xmf, problems):
    try:
        root = ElementTree.parse(xmf).getroot()
    except (ElementTree.ParseError, OSError) as error:
        problems.append(f"{xmf}: does not parse: {error}")
        return None
    domain = root.find("Domain")
    if root.tag != "Xdmf" or domain is None:
        problems.append(f"{xmf}: not an Xdmf document with a Domain")
        return None
    folder = os.path.dirname(os.path.abspath(xmf))
    top = domain.find("Grid")
    if top is None:
        problems.append(f"{xmf}: no Grid")
        return None
    if top.get("GridType") == "Collection":
        grids = top.findall("Grid")
        if top.get("CollectionType") != "Temporal" or not grids:
            problems.append(f"{xmf}: a collection that is not a temporal series of grids")
            return None
    else:
        grids = [top]
    results = [check_grid(h5py, np, g, folder, problems, f"{xmf} grid {k}")
               for k, g in enumerate(grids)]
    times = [r[0] for r in results if r]
    if any(b <= a for a, b in zip(times, times[1:])):
        problems.append(f"{xmf}: times do not increase: {times}")
    return results


def paraview_points(xmf):
    from paraview.simple import XDMFReader, servermanager

    reader = XDMFReader(FileNames=[os.path.abspath(xmf)])
    steps = list(reader.TimestepValues) if reader.TimestepValues else []
    if steps:
        reader.UpdatePipeline(steps[-1])
    else:
        reader.UpdatePipeline()
    data = servermanager.Fetch(reader)
    if hasattr(data, "GetNumberOfPoints"):
        return data.GetNumberOfPoints(), len(steps)
    return -1, len(steps)


def main(argv):
    use_paraview = "--paraview" in argv[1:]
    files = [a for a in argv[1:] if a != "--paraview"]
    if not files:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    h5py, np = require("h5py", "numpy")
    if use_paraview:
        try:
            import paraview.simple  # noqa: F401
        except ImportError as error:
            print(f"ParaView's Python modules cannot be imported with {sys.executable} ({error}); "
                  "install Debian's python3-paraview (SPH_WITH_PARAVIEW=1 tools/check does)")
            return SKIP
    problems = []
    report = []
    for xmf in files:
        results = check_file(h5py, np, xmf, problems)
        if not results or None in results:
            continue
        items = sum(r[2] for r in results)
        line = f"{os.path.basename(xmf)}: {len(results)} grid(s), {items} datasets checked"
        if use_paraview:
            points, steps = paraview_points(xmf)
            expected = results[-1][1]
            if points != expected:
                problems.append(f"{xmf}: ParaView reads {points} points, expected {expected}")
            if len(results) > 1 and steps != len(results):
                problems.append(f"{xmf}: ParaView sees {steps} time steps, expected {len(results)}")
            line += f"; ParaView: {points} points, {steps} time steps"
        report.append(line)
    for problem in problems:
        print(problem)
    if problems:
        return 1
    print("\n".join(report))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
