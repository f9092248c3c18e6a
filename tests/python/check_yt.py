#!/usr/bin/env python3
"""Check that yt loads a snapshot, by the documented way, and sees the stored data.

Usage: check_yt.py SNAPSHOT

Loads SNAPSHOT with tools/sph_yt.load (yt's SWIFT frontend, with the
periodicity padded to three axes for 1D and 2D), reads the gas density,
smoothing length and positions per particle, and compares them, sorted by
ParticleIDs, with what h5py reads from the file: densities with
PartType0/Densities, smoothing lengths with PartType0/SmoothingLength (the
support radius), positions with PartType0/Coordinates. Exit status: 0 equal
to 1e-12 relative; 1 different, or yt failed; 77 (printing the reason), which
the C++ test reports as a skip, when yt, h5py or numpy cannot be imported.
"""
import os
import sys

from checks import require

RELATIVE_TOLERANCE = 1e-12
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))


def worst_difference(np, ours, theirs):
    scale = np.maximum(np.abs(ours), np.finfo(np.float64).tiny)
    return float(np.max(np.abs(theirs - ours) / scale)) if ours.size else 0.0


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    path = argv[1]
    h5py, np, yt, sph_yt = require("h5py", "numpy", "yt", "sph_yt")

    yt.set_log_level(40)  # errors only: keep the test output readable
    with h5py.File(path, "r") as f:
        part = f["PartType0"]
        stored = {
            "density": part["Densities"][...],
            "smoothing_length": part["SmoothingLength"][...],
            "x": part["Coordinates"][:, 0],
        }
        stored_ids = part["ParticleIDs"][...]
        dimension = int(f["Header"].attrs["Dimension"][0])

    try:
        ds = sph_yt.load(path)
        ad = ds.all_data()
        seen = {
            "density": ad[("gas", "density")].to_value("code_mass/code_length**3"),
            "smoothing_length": ad[("PartType0", "smoothing_length")].to_value("code_length"),
            "x": ad[("PartType0", "particle_position_x")].to_value("code_length"),
        }
        yt_ids = np.asarray(ad[("PartType0", "ParticleIDs")]).astype(np.int64)
    except Exception as error:  # any failure to load is a failed check, not a skip
        print(f"yt {yt.__version__} could not read {path} through sph_yt.load: "
              f"{type(error).__name__}: {error}")
        return 1
    if yt_ids.shape != stored_ids.shape or not np.array_equal(np.sort(stored_ids), np.sort(yt_ids)):
        print(f"yt sees {yt_ids.size} particles with other ParticleIDs than the "
              f"{stored_ids.size} in the file")
        return 1
    ours_order = np.argsort(stored_ids, kind="stable")
    theirs_order = np.argsort(yt_ids, kind="stable")
    report = []
    for name in stored:
        worst = worst_difference(np, np.asarray(stored[name], dtype=np.float64)[ours_order],
                                 np.asarray(seen[name], dtype=np.float64)[theirs_order])
        if worst > RELATIVE_TOLERANCE:
            print(f"yt's {name} differs from the file's: worst relative difference {worst:.3e}")
            return 1
        report.append(f"{name} {worst:.1e}")
    print(f"yt {yt.__version__}: {stored_ids.size} particles match (Dimension {dimension}, "
          f"yt dimensionality {ds.dimensionality}, periodicity {ds.periodicity}; worst relative "
          f"differences: {', '.join(report)})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
