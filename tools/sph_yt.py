"""Load sph snapshots in yt, in 1D, 2D and 3D.

    import sys; sys.path.insert(0, "tools")
    import sph_yt
    ds = sph_yt.load("output/sod/snapshot_0004.h5")
    yt.ProjectionPlot(ds, "z", ("gas", "density"))

`load(path)` is `yt.load(path)` with two corrections that yt 4.1 (Debian's
python3-yt) needs for these files:

- Periodicity. yt 4.1's SWIFT frontend sets `ds._periodicity` to a list of
  `Header/Dimension` entries, but its particle index (ParticleBitmap) always
  reads three, so 1D and 2D files fail with an IndexError as soon as data is
  read (docs/yt-swift-periodicity.md). `load` sets all three entries, per
  axis from `Header/Boundary` (0 periodic, 1 open), where yt would take
  `RuntimePars/PeriodicBoundariesOn` for every axis; axes beyond the
  dimension are not periodic.
- Kernel. yt assumes the cubic spline; `load` sets `ds.kernel_name` to the
  kernel named in `HydroScheme` (yt 4.1's projections still use the cubic
  spline whatever the name; its other kernel operations follow it).

yt reads `PartType0/SmoothingLength`, which these snapshots hold as the
kernel's support radius, the radius yt's kernels vanish at, so projections
and slices come out right. (yt 4.4 and later read `SmoothingLengths` first,
which holds SWIFT's h, as in SWIFT's own snapshots; see HydroScheme.)
"""

import h5py

# HydroScheme "Kernel function" -> yt's kernel_name.
YT_KERNELS = {
    "cubic_spline": "cubic",
    "quartic_spline": "quartic",
    "quintic_spline": "quintic",
    "wendland_c2": "wendland2",
    "wendland_c4": "wendland4",
    "wendland_c6": "wendland6",
}


def _text(value):
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def snapshot_layout(path):
    """(dimension, per-axis periodicity of 3 entries, kernel name) of a snapshot."""
    with h5py.File(path, "r") as f:
        header = f["Header"].attrs
        dimension = int(header["Dimension"][0] if header["Dimension"].ndim else header["Dimension"])
        if "Boundary" in header:
            periodic = [int(b) == 0 for b in header["Boundary"][:dimension]]
        else:
            periodic = [bool(int(f["RuntimePars"].attrs["PeriodicBoundariesOn"][0]))] * dimension
        kernel = _text(f["HydroScheme"].attrs.get("Kernel function", b"cubic_spline"))
    return dimension, tuple(periodic) + (False,) * (3 - dimension), kernel


def load(path, **kwargs):
    """yt.load(path, **kwargs), with the periodicity and kernel set as above."""
    import yt

    dimension, periodicity, kernel = snapshot_layout(path)
    ds = yt.load(path, **kwargs)
    ds._periodicity = periodicity
    if kernel in YT_KERNELS:
        ds.kernel_name = YT_KERNELS[kernel]
    return ds
