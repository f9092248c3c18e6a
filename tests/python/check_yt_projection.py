#!/usr/bin/env python3
"""Check that yt draws a uniform lattice flat.

Usage: check_yt_projection.py SNAPSHOT [TOLERANCE]

Loads SNAPSHOT (a uniform-density lattice filling its periodic box) with
tools/sph_yt.load and projects the gas density along z on a 64 x 64 buffer
covering the box. The column density must be flat: (max - min) / mean below
TOLERANCE (default 0.01). Exit status: 0 flat; 1 not flat, or yt failed;
77 (printing the reason), which the C++ test reports as a skip, when yt, h5py
or numpy cannot be imported.
"""
import os
import sys

from checks import require

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))


def main(argv):
    if len(argv) not in (2, 3):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    path = argv[1]
    tolerance = float(argv[2]) if len(argv) == 3 else 0.01
    np, yt, sph_yt = require("numpy", "yt", "sph_yt")
    yt.set_log_level(40)
    ds = sph_yt.load(path)
    width = ds.domain_width.to_value("code_length")
    projection = ds.proj(("gas", "density"), "z")
    buffer = projection.to_frb(ds.quan(width[0], "code_length"), 64,
                               center=ds.domain_center, height=ds.quan(width[1], "code_length"))
    column = np.asarray(buffer[("gas", "density")].to_value("code_mass/code_length**2"))
    mean = float(column.mean())
    spread = float((column.max() - column.min()) / mean)
    print(f"yt {yt.__version__}: column density mean {mean:.6g}, min {column.min():.6g}, "
          f"max {column.max():.6g}, (max - min) / mean = {spread:.3e} (tolerance {tolerance})")
    return 0 if spread < tolerance else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
