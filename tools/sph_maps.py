"""Pictures of a run beyond the 1D profile (used by tools/plot_run.py).

- maps: `sph map` interpolates a 2D snapshot (or the mid-plane slice of a 3D
  one) onto pixels with the run's own kernel and smoothing lengths; this
  module only draws the grid it writes;
- conservation: the energy and momentum error against time, from the run's
  statistics.csv;
- movie: a frame per snapshot, and an MP4 from them when ffmpeg is installed.
"""

import os
import shutil
import subprocess
import tempfile

import matplotlib.pyplot as plt
import numpy as np

FIELD_LABELS = {
    "density": r"density $\rho$",
    "pressure": r"pressure $P$",
    "internal_energy": r"internal energy $u$",
    "speed": r"speed $|\mathbf{v}|$",
}


class MapError(RuntimeError):
    pass


def read_map(sph, snapshot, field="density", pixels=256):
    """(metadata dict, ny x nx array) from `sph map`."""
    with tempfile.TemporaryDirectory() as tmp:
        grid = os.path.join(tmp, "map.txt")
        result = subprocess.run([sph, "map", snapshot, "--field", field, "--pixels", str(pixels),
                                 "--out", grid], capture_output=True, text=True)
        if result.returncode != 0:
            raise MapError(f"'{sph} map {snapshot}' failed (exit {result.returncode}): "
                           f"{result.stderr.strip()}")
        with open(grid) as fh:
            header = fh.readline().lstrip("#").split()
        meta = dict(item.split("=", 1) for item in header)
        values = np.loadtxt(grid, comments="#", ndmin=2)
    for key in ("nx", "ny", "dimension"):
        meta[key] = int(meta[key])
    for key in ("time", "x0", "x1", "y0", "y1", "z"):
        meta[key] = float(meta[key])
    return meta, values.reshape(meta["ny"], meta["nx"])


def draw_map(ax, meta, values, vmin=None, vmax=None):
    image = ax.imshow(values, origin="lower", cmap="viridis", interpolation="nearest",
                      extent=(meta["x0"], meta["x1"], meta["y0"], meta["y1"]),
                      vmin=vmin, vmax=vmax)
    ax.set_xlabel("$x$")
    ax.set_ylabel("$y$")
    ax.set_aspect("equal")
    return image


def map_title(scene, meta, particles):
    where = "" if meta["dimension"] == 2 else f", slice z = {meta['z']:.4g}"
    return (f"{scene}: {meta['field'].replace('_', ' ')} ({meta['dimension']}D{where})   "
            f"t = {meta['time']:.4g}   N = {particles}")


def save_map(path, meta, values, scene, particles, vmin=None, vmax=None):
    fig, ax = plt.subplots(figsize=(6.4, 5.4))
    image = draw_map(ax, meta, values, vmin, vmax)
    fig.colorbar(image, ax=ax, label=FIELD_LABELS.get(meta["field"], meta["field"]))
    ax.set_title(map_title(scene, meta, particles), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def read_statistics(path):
    data = np.genfromtxt(path, delimiter=",", names=True)
    return np.atleast_1d(data)


def plot_conservation(stats_csv, out, scene=""):
    """Relative energy error and momentum drift against time; returns `out`."""
    s = read_statistics(stats_csv)
    if s.size < 2:
        raise MapError(f"{stats_csv} has fewer than two rows; nothing to plot against time")
    t = s["time"]
    e0 = s["total_energy"][0]
    energy_error = np.abs(s["total_energy"] - e0) / max(abs(e0), 1e-300)
    # Momentum is measured against the largest momentum the gas has had,
    # M sqrt(2 K_max / M): a run that starts at rest (Sedov) has P = 0.
    mass = s["mass"][0]
    scale = mass * np.sqrt(2.0 * max(np.max(s["kinetic_energy"]), 1e-300) / mass)
    floor = 1e-17
    fig, (ax_e, ax_p) = plt.subplots(2, 1, figsize=(7, 6.4), sharex=True)
    ax_e.semilogy(t, np.maximum(energy_error, floor), color="tab:red")
    ax_e.set_ylabel(r"$|E(t) - E(0)| \,/\, |E(0)|$")
    ax_e.set_title(f"{scene}: conservation ({os.path.basename(stats_csv)}, {s.size} rows)",
                   fontsize=10)
    for axis, colour in zip("xyz", ("tab:blue", "tab:orange", "tab:green")):
        column = s[f"momentum_{axis}"]
        if np.all(column == 0) and axis != "x":
            continue
        ax_p.semilogy(t, np.maximum(np.abs(column - column[0]) / scale, floor), color=colour,
                      label=f"$P_{axis}$")
    ax_p.set_ylabel(r"$|P_k(t) - P_k(0)| \,/\, M v_{max}$")
    ax_p.set_xlabel("time $t$")
    ax_p.legend(fontsize="small")
    for ax in (ax_e, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def encode_movie(frame_pattern, out, fps=5):
    """MP4 from frames with ffmpeg; returns the path, or None without ffmpeg."""
    ffmpeg = shutil.which("ffmpeg")
    if not ffmpeg:
        return None
    # An even frame size, which the H.264 encoder requires.
    command = [ffmpeg, "-y", "-loglevel", "error", "-framerate", str(fps), "-i", frame_pattern,
               "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", out]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise MapError(f"ffmpeg failed (exit {result.returncode}): {result.stderr.strip()}")
    return out
