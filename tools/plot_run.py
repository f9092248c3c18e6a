#!/usr/bin/env python3
"""Plot a run against the exact solution, as maps and over time (run through tools/plot).

    tools/plot OUTPUT_DIR [--snapshot FILE] [--sph PATH_TO_SPH_BINARY] [--out PNG]
                          [--field density] [--pixels 256] [--movie]

OUTPUT_DIR is a folder written by `sph run SCENE --out DIR`. It writes there:
- <snapshot>.png: the particles against the exact profile. The exact solution
  comes from the C++ code: `sph compare SNAPSHOT --format json` for the errors
  (exit status 3: the problem has no exact solution, so only the particles are
  drawn) and `sph compare SNAPSHOT --profile CSV` for the exact profile.
  Profiles against "x" are drawn over the profile's x range; profiles against
  "r" against the distance from the box centre;
- <snapshot>_map.png (2D and 3D runs): the field interpolated by `sph map` with
  the run's kernel, the whole box in 2D, the mid-plane z slice in 3D;
- conservation.png: energy and momentum error against time (statistics.csv);
- with --movie: frames/frame_NNNN.png for every snapshot (maps in 2D and 3D,
  with one colour scale; profiles in 1D), and movie.mp4 when ffmpeg is there.
"""

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import sph_maps  # noqa: E402
from sph_paths import default_sph  # noqa: E402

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


def all_snapshots(output_dir):
    found = sorted((int(m.group(1)), name) for name in os.listdir(output_dir)
                   for m in [re.fullmatch(r"snapshot_(\d+)\.h5", name)] if m)
    return [os.path.join(output_dir, name) for _, name in found]


def plot_profile(snapshot, out, sph):
    """The particles of one snapshot against the exact profile."""
    stem = os.path.splitext(os.path.basename(snapshot))[0]
    snap = read_snapshot(snapshot)
    info, profile = run_compare(sph, snapshot)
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
    return out


def plot_maps(output_dir, snapshot, sph, field, pixels):
    stem = os.path.splitext(os.path.basename(snapshot))[0]
    meta, values = sph_maps.read_map(sph, snapshot, field, pixels)
    snap = read_snapshot(snapshot)
    return sph_maps.save_map(os.path.join(output_dir, f"{stem}_map.png"), meta, values,
                             snap["scene"] or stem, len(snap["density"]))


def make_movie(output_dir, sph, field, pixels):
    """A frame per snapshot in OUTPUT_DIR/frames, and movie.mp4 with ffmpeg."""
    snapshots = all_snapshots(output_dir)
    frames = os.path.join(output_dir, "frames")
    os.makedirs(frames, exist_ok=True)
    for name in os.listdir(frames):
        if re.fullmatch(r"frame_\d+\.png", name):
            os.remove(os.path.join(frames, name))
    dimension = read_snapshot(snapshots[0])["dimension"]
    if dimension >= 2:
        maps = [sph_maps.read_map(sph, path, field, pixels) for path in snapshots]
        # One colour scale for the whole movie, so that colours mean the same in every frame.
        vmin = min(float(v.min()) for _, v in maps)
        vmax = max(float(v.max()) for _, v in maps)
        for k, (path, (meta, values)) in enumerate(zip(snapshots, maps)):
            snap = read_snapshot(path)
            sph_maps.save_map(os.path.join(frames, f"frame_{k:04d}.png"), meta, values,
                              snap["scene"], len(snap["density"]), vmin, vmax)
    else:
        for k, path in enumerate(snapshots):
            plot_profile(path, os.path.join(frames, f"frame_{k:04d}.png"), sph)
    movie = sph_maps.encode_movie(os.path.join(frames, "frame_%04d.png"),
                                  os.path.join(output_dir, "movie.mp4"))
    print(f"{frames}/ ({len(snapshots)} frames)")
    if movie:
        print(movie)
    else:
        print("tools/plot: no ffmpeg, so no movie.mp4 (the frames are there); "
              "install it with: sudo apt-get install -y ffmpeg", file=sys.stderr)


def main():
    parser = argparse.ArgumentParser(
        prog="tools/plot",
        description="Plot a run: profiles against the exact solution, maps, conservation, movie.")
    parser.add_argument("output_dir", metavar="OUTPUT_DIR",
                        help="run folder written by 'sph run SCENE --out DIR' (or a snapshot file)")
    parser.add_argument("--snapshot", metavar="FILE",
                        help="snapshot to plot (default: the highest snapshot_NNNN.h5)")
    parser.add_argument("--sph", metavar="PATH", default=default_sph(),
                        help="sph binary (default: %(default)s)")
    parser.add_argument("--out", metavar="PNG",
                        help="profile image to write (default: OUTPUT_DIR/<snapshot stem>.png)")
    parser.add_argument("--field", default="density", choices=sorted(sph_maps.FIELD_LABELS),
                        help="field of the 2D map or 3D slice (default: %(default)s)")
    parser.add_argument("--pixels", type=int, default=256,
                        help="pixels along the longer side of a map (default: %(default)s)")
    parser.add_argument("--movie", action="store_true",
                        help="also a frame per snapshot in OUTPUT_DIR/frames and movie.mp4")
    args = parser.parse_args()
    if args.pixels < 1:
        fail(f"--pixels must be at least 1, not {args.pixels}")

    output_dir = args.output_dir
    snapshot = args.snapshot
    if os.path.isfile(output_dir) and not snapshot:
        snapshot, output_dir = output_dir, os.path.dirname(output_dir) or "."
    if not os.path.isdir(output_dir):
        fail(f"{output_dir} is not a directory")
    snapshot = find_snapshot(output_dir, snapshot)
    stem = os.path.splitext(os.path.basename(snapshot))[0]
    print(plot_profile(snapshot, args.out or os.path.join(output_dir, stem + ".png"), args.sph))
    try:
        if read_snapshot(snapshot)["dimension"] >= 2:
            print(plot_maps(output_dir, snapshot, args.sph, args.field, args.pixels))
        stats = os.path.join(output_dir, "statistics.csv")
        if os.path.isfile(stats) and sph_maps.read_statistics(stats).size >= 2:
            print(sph_maps.plot_conservation(stats, os.path.join(output_dir, "conservation.png"),
                                             read_snapshot(snapshot)["scene"]))
        if args.movie:
            make_movie(output_dir, args.sph, args.field, args.pixels)
    except sph_maps.MapError as e:
        fail(str(e))


if __name__ == "__main__":
    main()
