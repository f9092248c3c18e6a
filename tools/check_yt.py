#!/usr/bin/env python3
"""Check that yt loads a snapshot and sees the densities we stored.

Usage: check_yt.py SNAPSHOT

Loads SNAPSHOT with yt (its SWIFT frontend), reads the gas density per
particle, and compares it, sorted by ParticleIDs, with PartType0/Densities as
read directly with h5py. Exit status: 0 equal to 1e-12 relative; 1 different,
or yt failed; 77 (printing the reason), which the C++ test reports as a skip,
when yt, h5py or numpy cannot be imported, or when yt rejects a 1D/2D snapshot
with its known IndexError but reads it correctly with the periodicity padded
to three axes (yt 4.1's SWIFT frontend bug).
"""
import sys

SKIP = 77
RELATIVE_TOLERANCE = 1e-12


def compare(yt, np, path, stored_density, stored_ids, pad_periodicity):
    """Load with yt; return (ds, worst relative difference), or (ds, None) after
    printing why the densities do not match."""
    ds = yt.load(path)
    if pad_periodicity:
        ds._periodicity = tuple(ds.periodicity) + (False,) * (3 - len(ds.periodicity))
    ad = ds.all_data()
    try:
        density = ad[("gas", "density")]
    except Exception:  # yt names the field differently in some versions
        density = ad[("PartType0", "Density")]
    yt_density = np.asarray(density.to_value(), dtype=np.float64)
    yt_ids = np.asarray(ad[("PartType0", "ParticleIDs")]).astype(np.int64)

    if yt_density.shape != stored_density.shape:
        print(f"yt sees {yt_density.size} particles, the file holds {stored_density.size}")
        return ds, None
    if not np.array_equal(np.sort(stored_ids), np.sort(yt_ids)):
        print("yt's ParticleIDs differ from the stored ones")
        return ds, None
    ours = stored_density[np.argsort(stored_ids, kind="stable")]
    theirs = yt_density[np.argsort(yt_ids, kind="stable")]
    scale = np.maximum(np.abs(ours), np.finfo(np.float64).tiny)
    worst = float(np.max(np.abs(theirs - ours) / scale)) if ours.size else 0.0
    if worst > RELATIVE_TOLERANCE:
        print(f"density differs: worst relative difference {worst:.3e}")
        return ds, None
    return ds, worst


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    path = argv[1]
    try:
        import h5py
        import numpy as np
        import yt
    except ImportError as error:
        print(f"cannot import {error.name or error} with {sys.executable}")
        return SKIP

    yt.set_log_level(40)  # errors only: keep the test output readable
    with h5py.File(path, "r") as f:
        stored_density = f["PartType0/Densities"][...]
        stored_ids = f["PartType0/ParticleIDs"][...]
        dimension = int(f["Header"].attrs["Dimension"])

    try:
        ds, worst = compare(yt, np, path, stored_density, stored_ids, pad_periodicity=False)
    except Exception as error:  # any failure to load is a failed check, not a skip
        failure = f"yt {yt.__version__} could not read {path}: {type(error).__name__}: {error}"
        if not (dimension < 3 and isinstance(error, IndexError)):
            print(failure)
            return 1
        # yt 4.1's SWIFT frontend sets a periodicity with Dimension entries, and
        # its particle index then reads the third one. The file is not at fault
        # if the data read correctly once the periodicity is padded to 3 axes.
        try:
            ds, worst = compare(yt, np, path, stored_density, stored_ids, pad_periodicity=True)
        except Exception as second:
            print(f"{failure}; with the periodicity padded: {type(second).__name__}: {second}")
            return 1
        if worst is None:
            return 1
        print(f"{failure} (yt's SWIFT frontend gives a {dimension}D dataset a periodicity with "
              f"{dimension} entries; its ParticleBitmap indexes 3). With ds._periodicity "
              f"padded to 3 entries yt reads the file and the densities match "
              f"(worst relative difference {worst:.1e}).")
        return SKIP
    if worst is None:
        return 1
    print(f"yt {yt.__version__}: {stored_density.size} densities match (Dimension {dimension}, "
          f"yt dimensionality {ds.dimensionality}, worst relative difference {worst:.1e})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
