#!/usr/bin/env python3
"""Plot an SPH snapshot against the exact solution (run through tools/plot).

    tools/plot OUTPUT_DIR [--snapshot FILE] [--sph PATH_TO_SPH_BINARY] [--out PNG]

OUTPUT_DIR is a folder written by `sph run SCENE --out DIR`. The exact solution
comes from the C++ code: `sph compare SNAPSHOT --format json` for the errors
(exit status 3: the problem has no exact solution, so only the particles are
drawn) and `sph compare SNAPSHOT --profile CSV` for the exact profile.
Profiles against "x" are drawn over the profile's x range; profiles against
"r" against the distance from the box centre.
"""

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

LABELS = {
    "density": r"density $\rho$",
    "velocity": "velocity",
    "pressure": r"pressure $P$",
    "internal_energy": r"internal energy $u$",
}
DEFAULT_COLUMNS = ["density", "velocity", "pressure", "internal_energy"]


def fail(message):
    print(f"tools/plot: {message}", file=sys.stderr)
    sys.exit(1)


def text(value):
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return text(value[()])
    return str(value)


def find_snapshot(output_dir, snapshot):
    if snapshot:
        for path in (snapshot, os.path.join(output_dir, snapshot)):
            if os.path.isfile(path):
                return path
        if snapshot.isdigit():
            path = os.path.join(output_dir, f"snapshot_{int(snapshot):04d}.h5")
            if os.path.isfile(path):
                return path
        fail(f"snapshot '{snapshot}' not found (also looked in {output_dir})")
    found = []
    for name in os.listdir(output_dir):
        m = re.fullmatch(r"snapshot_(\d+)\.h5", name)
        if m:
            found.append((int(m.group(1)), name))
    if not found:
        fail(f"no snapshot_NNNN.h5 files in {output_dir}")
    return os.path.join(output_dir, max(found)[1])


def read_snapshot(path):
    with h5py.File(path, "r") as f:
        header = f["Header"].attrs
        part = f["PartType0"]
        snap = {
            "dimension": int(header["Dimension"]),
            "time": float(header["Time"]),
            "box_size": np.asarray(header["BoxSize"], dtype=float).reshape(-1),
            "box_lower": np.asarray(header["BoxLower"], dtype=float).reshape(-1)
            if "BoxLower" in header else None,
            "scene": text(header["Scene"]) if "Scene" in header else "",
            "pos": np.asarray(part["Coordinates"], dtype=float).reshape(-1, 3),
            "vel": np.asarray(part["Velocities"], dtype=float).reshape(-1, 3),
            "density": np.asarray(part["Densities"], dtype=float),
            "pressure": np.asarray(part["Pressures"], dtype=float),
            "internal_energy": np.asarray(part["InternalEnergies"], dtype=float),
        }
        params = f["Parameters"].attrs if "Parameters" in f else {}
        snap["generator"] = text(params["problem.generator"]) if "problem.generator" in params else ""
    if snap["box_lower"] is None:
        snap["box_lower"] = np.zeros_like(snap["box_size"])
    return snap


def run_compare(sph, snapshot):
    """Returns (info dict or None, profile (coordinate, columns, data) or None)."""
    if not (os.path.isfile(sph) and os.access(sph, os.X_OK)):
        print(f"tools/plot: warning: no sph binary at {sph} (build it or pass --sph); "
              "plotting the particles only", file=sys.stderr)
        return None, None
    result = subprocess.run([sph, "compare", snapshot, "--format", "json"],
                            capture_output=True, text=True)
    info = None
    try:
        info = json.loads(result.stdout)
    except ValueError:
        pass
    if result.returncode == 3:
        return info, None
    if result.returncode != 0 or info is None:
        print(f"tools/plot: warning: '{sph} compare' failed (exit {result.returncode}): "
              f"{result.stderr.strip()}; plotting the particles only", file=sys.stderr)
        return info, None
    with tempfile.TemporaryDirectory() as tmp:
        csv = os.path.join(tmp, "profile.csv")
        result = subprocess.run([sph, "compare", snapshot, "--profile", csv],
                                capture_output=True, text=True)
        if result.returncode != 0 or not os.path.isfile(csv):
            print(f"tools/plot: warning: could not get the exact profile (exit {result.returncode}): "
                  f"{result.stderr.strip()}", file=sys.stderr)
            return info, None
        with open(csv) as fh:
            names = [c.strip() for c in fh.readline().strip().split(",")]
        data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    return info, (names[0], names[1:], data)


def particle_values(snap, name, coordinate, centre):
    """Per-particle values matching an exact-profile column, or None."""
    if name == "velocity":
        if coordinate == "r":
            d = snap["dimension"]
            offset = snap["pos"][:, :d] - centre
            r = np.linalg.norm(offset, axis=1)
            with np.errstate(invalid="ignore", divide="ignore"):
                vr = np.sum(snap["vel"][:, :d] * offset, axis=1) / r
            return np.where(r > 0, vr, 0.0)
        return snap["vel"][:, 0]
    return snap.get(name)


def main():
    parser = argparse.ArgumentParser(
        prog="tools/plot", description="Plot an SPH snapshot against the exact solution.")
    parser.add_argument("output_dir", metavar="OUTPUT_DIR",
                        help="run folder written by 'sph run SCENE --out DIR' (or a snapshot file)")
    parser.add_argument("--snapshot", metavar="FILE",
                        help="snapshot to plot (default: the highest snapshot_NNNN.h5)")
    parser.add_argument("--sph", metavar="PATH", default=os.path.join(REPO, "build", "bin", "sph"),
                        help="sph binary (default: %(default)s)")
    parser.add_argument("--out", metavar="PNG",
                        help="image to write (default: OUTPUT_DIR/<snapshot stem>.png)")
    args = parser.parse_args()

    output_dir = args.output_dir
    snapshot = args.snapshot
    if os.path.isfile(output_dir) and not snapshot:
        snapshot, output_dir = output_dir, os.path.dirname(output_dir) or "."
    if not os.path.isdir(output_dir):
        fail(f"{output_dir} is not a directory")
    snapshot = find_snapshot(output_dir, snapshot)
    stem = os.path.splitext(os.path.basename(snapshot))[0]
    out = args.out or os.path.join(output_dir, stem + ".png")

    snap = read_snapshot(snapshot)
    info, profile = run_compare(args.sph, snapshot)
    d = snap["dimension"]
    centre = snap["box_lower"][:d] + 0.5 * snap["box_size"][:d]
    n = len(snap["density"])

    if profile:
        coordinate, columns, data = profile
        grid = data[:, 0]
        half = 0.5 * (grid[1] - grid[0]) if len(grid) > 1 else 0.0
        lo, hi = grid.min() - half, grid.max() + half
        if coordinate == "r":
            lo = max(lo, 0.0)
    else:
        coordinate, columns, data = "x", DEFAULT_COLUMNS, None
        lo = snap["box_lower"][0]
        hi = lo + snap["box_size"][0]

    if coordinate == "r":
        xs = np.linalg.norm(snap["pos"][:, :d] - centre, axis=1)
        xlabel = r"$r = |\mathbf{x} - \mathbf{x}_c|$"
    else:
        xs = snap["pos"][:, 0]
        xlabel = "$x$"
    shown = (xs >= lo) & (xs <= hi)

    panels = len(columns)
    ncols = 1 if panels == 1 else 2
    nrows = math.ceil(panels / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(6 * ncols, 4.2 * nrows), squeeze=False)
    for k, name in enumerate(columns):
        ax = axes[k // ncols][k % ncols]
        values = particle_values(snap, name, coordinate, centre)
        if values is not None:
            ax.plot(xs[shown], values[shown], ".", ms=3, color="tab:blue", alpha=0.7,
                    label=f"SPH ({int(shown.sum())} particles)", zorder=2)
        if data is not None:
            ax.plot(data[:, 0], data[:, k + 1], "-", lw=1.3, color="black",
                    label="exact", zorder=3)
        label = LABELS.get(name, name.replace("_", " "))
        if name == "velocity":
            label += r" $v_r$" if coordinate == "r" else r" $v_x$"
        ax.set_ylabel(label)
        ax.set_xlabel(xlabel)
        ax.set_xlim(lo, hi)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    for k in range(panels, nrows * ncols):
        axes[k // ncols][k % ncols].set_visible(False)

    scene = (info or {}).get("scene") or snap["scene"] or stem
    generator = (info or {}).get("generator") or snap["generator"]
    title = f"{scene}"
    if generator:
        title += f" ({generator}, {d}D)"
    title += f"   t = {snap['time']:.4g}   N = {n}"
    errors = (info or {}).get("errors") or {}
    if "L1_density" in errors:
        title += f"   L1(density) = {errors['L1_density']:.3g}"
    elif data is None:
        title += "   (no exact solution)"
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    print(out)


if __name__ == "__main__":
    main()
