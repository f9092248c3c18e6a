#!/usr/bin/env python3
"""Write a snapshot as ASCII columns that splash reads (Debian's splash 3.6
is built without HDF5).

Usage: tools/sph_ascii.py SNAPSHOT... [--out FOLDER]

For each snapshot_NNNN.h5 writes snapshot_NNNN.txt beside it (or in FOLDER):

    # 2.00000000000000011e-01  time
    # 1.66666666666666674e+00  gamma
    # sph snapshot_0004.h5: 1D, 450 particles, kernel cubic_spline; h is the support radius / 2
    #   x  vx  m  h  rho  u  P  id
    <one row per particle>

splash takes the time from the first header line with a decimal point and
gamma from the next one between 1 and 2, and the columns from the labels of
the last header line (x, y, z are the coordinates; m, h and rho allow
rendering). splash's kernel is the cubic spline with support 2h, so the h
column is half the support radius (PartType0/SmoothingLength / 2): equal to
this code's h for the cubic spline, and the same support for other kernels.

Then, for example:
    splash -ascii output/sod/snapshot_0004.txt -x x -y rho
    splash -ascii output/sedov/snapshot_0001.txt -x x -y y -render rho -dev sedov.png
"""
import argparse
import os
import sys


def text(value):
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def scalar(value):
    return value[0] if getattr(value, "ndim", 0) else value


def export(h5py, np, path, folder=None):
    with h5py.File(path, "r") as f:
        header, part = f["Header"].attrs, f["PartType0"]
        dimension = int(scalar(header["Dimension"]))
        time = float(scalar(header["Time"]))
        gamma = float(scalar(f["HydroScheme"].attrs["Adiabatic index"]))
        kernel = text(f["HydroScheme"].attrs["Kernel function"])
        axes = "xyz"[:dimension]
        columns = [(a, part["Coordinates"][:, k]) for k, a in enumerate(axes)]
        columns += [("v" + a, part["Velocities"][:, k]) for k, a in enumerate(axes)]
        columns += [
            ("m", part["Masses"][...]),
            ("h", part["SmoothingLength"][...] / 2.0),
            ("rho", part["Densities"][...]),
            ("u", part["InternalEnergies"][...]),
            ("P", part["Pressures"][...]),
            ("id", part["ParticleIDs"][...]),
        ]
    n = len(columns[0][1])
    out_folder = folder if folder else os.path.dirname(os.path.abspath(path))
    out = os.path.join(out_folder, os.path.splitext(os.path.basename(path))[0] + ".txt")
    with open(out, "w") as stream:
        # Always with a decimal point: splash takes the time from such a line only.
        stream.write(f"# {time:.17e}  time\n# {gamma:.17e}  gamma\n")
        stream.write(f"# sph {os.path.basename(path)}: {dimension}D, {n} particles, kernel "
                     f"{kernel}; h is the support radius / 2\n")
        stream.write("#   " + "  ".join(name for name, _ in columns) + "\n")
        data = np.column_stack([np.asarray(values, dtype=np.float64) for _, values in columns])
        formats = ["%.17g"] * (len(columns) - 1) + ["%d"]
        np.savetxt(stream, data, fmt=formats, delimiter="  ")
    return out


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("snapshots", nargs="+", help="snapshot_NNNN.h5 files")
    parser.add_argument("--out", help="folder for the .txt files (default: beside each snapshot)")
    args = parser.parse_args(argv[1:])
    try:
        import h5py
        import numpy as np
    except ImportError as error:
        print(f"sph_ascii: cannot import {error.name}; install python3-h5py python3-numpy",
              file=sys.stderr)
        return 1
    for path in args.snapshots:
        try:
            print(export(h5py, np, path, args.out))
        except (OSError, KeyError) as error:
            print(f"sph_ascii: {path}: {error}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
