#!/usr/bin/env python3
"""What accuracy costs in time: a work-precision study (run through tools/accuracy_cost).

Runs a scene at several resolutions with several kernels and integrators, and
writes into --out:
  results.csv           one row per setting: its cost (steps, right-hand-side
                        evaluations, median wall time) and its error
  results.md            the same as tables, the Pareto front, the fastest
                        setting per error level, the best setting per time
                        budget, and the fitted convergence orders
  work_precision.png    error against wall time (log-log), Pareto front drawn
  convergence.png       error against particle count, with the fitted order
                        p of error ~ N^-p per series in the legend

The errors come from `sph compare FINAL_SNAPSHOT --format json` (the exact
solution lives in the C++ code only); the energy error, the counters and the
wall time (measured inside sph) from the run's summary.json. Each run writes
only its final snapshot (output.every = 0).

Timing on a shared machine is noisy, so every setting runs --repeats times,
the runs are interleaved (repeat loop outermost, settings shuffled with a fixed
seed inside it), and the wall time reported is the median. OMP_NUM_THREADS is
taken from the environment (left unset by default) and recorded in results.md.

A run that fails is recorded in results.csv (status "failed" and the message),
the sweep goes on, and the exit status is 1 at the end. Exit 2: bad arguments.
"""

import argparse
import csv
import json
import math
import os
import platform
import random
import re
import shutil
import statistics
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import ticker  # noqa: E402
from sph_paths import default_sph  # noqa: E402
import numpy as np  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOOL = "tools/accuracy_cost"

# Each kernel at its default eta for the sweep's dimension (Kernel::default_eta,
# listed by `sph kernels`): what a scene that names no kernel.eta runs with.
# h = eta (m / rho)^(1/D).
DEFAULT_ETA = "default"
DEFAULT_KERNELS = [("cubic_spline", DEFAULT_ETA), ("quintic_spline", DEFAULT_ETA),
                   ("wendland_c4", DEFAULT_ETA)]
FULL_INTEGRATORS = ["leapfrog"] + [
    f"arkode:{method}:{rtol}"
    for method in ("bogacki_shampine_3", "dormand_prince_5")
    for rtol in ("1e-3", "1e-4", "1e-5")
]
# The built-in sweeps. Sod in 1D: the resolution must be a multiple of 8 (the
# right state has 1/8 of the density and equal-mass particles).
BUILTIN = {
    "sod": {"dimension": 1, "resolutions": [64, 128, 256, 512, 1024],
            "integrators": FULL_INTEGRATORS},
    # 2D runs cost far more; three integrators keep the sweep to minutes.
    "sedov": {"dimension": 2, "resolutions": [32, 48, 64],
              "integrators": ["leapfrog", "arkode:bogacki_shampine_3:1e-4",
                              "arkode:dormand_prince_5:1e-4"]},
}
DEFAULT_PLAN = ["sod", "sedov"]
QUICK = {"scene": "sod", "resolutions": [64, 128, 256],
         "kernels": [("cubic_spline", DEFAULT_ETA)],
         "integrators": ["leapfrog", "arkode:bogacki_shampine_3:1e-3"], "repeats": 1}
# Keys the sweep sets itself; --set may not override them.
SWEPT_KEYS = {"problem.resolution", "problem.dimension", "kernel.name", "kernel.eta",
              "integrator.name", "integrator.arkode.method", "integrator.arkode.rtol", "output.every"}
COLUMNS = ["scene", "dimension", "particles", "resolution", "kernel", "eta", "integrator",
           "method", "rtol", "steps", "rhs_evaluations", "wall_seconds", "L1_density",
           "L1_velocity", "L1_pressure", "energy_error"]
TAIL_COLUMNS = ["repeats", "wall_seconds_min", "wall_seconds_max", "status", "message"]
SHORT_METHOD = {"heun_euler_2": "HE2", "bogacki_shampine_3": "BS3", "zonneveld_4": "Z4",
                "dormand_prince_5": "DP5"}
# Markers in the order the integrator settings first appear in a sweep.
INTEGRATOR_MARKERS = ["o", "^", "v", "s", "D", "P", "X", "*", "<", ">", "h"]


class UsageError(Exception):
    pass


def say(message):
    print(message, flush=True)


def warn(message):
    print(f"{TOOL}: {message}", file=sys.stderr, flush=True)


# ---------------------------------------------------------------- arguments


def split_list(values):
    """['a,b', 'c'] -> ['a', 'b', 'c']: lists may be given with spaces or commas."""
    out = []
    for value in values or []:
        out.extend(part for part in value.split(",") if part.strip())
    return [part.strip() for part in out]


def parse_kernel(spec):
    name, _, eta = spec.partition(":")
    if not re.fullmatch(r"[a-z0-9_]+", name):
        raise UsageError(f"--kernels: '{spec}' is not NAME or NAME:ETA")
    if eta and eta != DEFAULT_ETA:
        try:
            if not float(eta) > 0:
                raise ValueError
        except ValueError:
            raise UsageError(
                f"--kernels: the eta in '{spec}' must be a positive number or '{DEFAULT_ETA}'")
    return name, eta or None


def parse_integrator(spec):
    """'leapfrog' or 'arkode[:METHOD[:RTOL]]' -> (name, method or None, rtol text or None)."""
    parts = spec.split(":")
    if parts[0] == "leapfrog" and len(parts) == 1:
        return "leapfrog", None, None
    if parts[0] == "arkode" and len(parts) <= 3:
        method = parts[1] if len(parts) > 1 and parts[1] else None
        rtol = parts[2] if len(parts) > 2 and parts[2] else None
        if rtol is not None:
            try:
                if not float(rtol) > 0:
                    raise ValueError
            except ValueError:
                raise UsageError(
                    f"--integrators: the tolerance in '{spec}' must be a positive number")
        return "arkode", method, rtol
    raise UsageError(f"--integrators: '{spec}' is not 'leapfrog' or 'arkode:METHOD:RTOL'")


def parse_resolution(text):
    try:
        value = int(text)
        if value <= 0:
            raise ValueError
    except ValueError:
        raise UsageError(f"--resolutions: '{text}' is not a positive whole number")
    return value


def build_parser():
    parser = argparse.ArgumentParser(
        prog=TOOL, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="""defaults:
  Without --scene, two sweeps run: Sod in 1D at resolutions 64 128 256 512 1024
  (16x in N) with every kernel and integrator below, and Sedov in 2D at 32 48 64
  with leapfrog, arkode:bogacki_shampine_3:1e-4 and arkode:dormand_prince_5:1e-4.
  The Sedov sweep is skipped, with a message, if there is no scene 'sedov'.
  Kernels: cubic_spline:default quintic_spline:default wendland_c4:default, each
  at its default eta for the sweep's dimension (sph kernels); the eta used is in
  the results.
  Integrators: leapfrog, arkode:{bogacki_shampine_3,dormand_prince_5}:{1e-3,1e-4,1e-5}.
  --quick: Sod 1D at 64 128 256, cubic_spline:default, leapfrog and
  arkode:bogacki_shampine_3:1e-3, one repeat (seconds).

examples:
  tools/accuracy_cost --quick --out /tmp/ac
  tools/accuracy_cost --scene sod --resolutions 64 256 1024 --kernels wendland_c4:1.5 \\
      --integrators leapfrog arkode:dormand_prince_5:1e-6 --repeats 5
  tools/accuracy_cost --scene my_scene.toml --dimension 2 --resolutions 32,64,128 \\
      --set time.end=0.05 --metric L1_density""")
    parser.add_argument("--out", metavar="DIR",
                        default=os.path.join(REPO, "output", "accuracy_cost"),
                        help="output folder (default: %(default)s)")
    parser.add_argument("--sph", metavar="PATH", default=default_sph(),
                        help="sph binary (default: %(default)s)")
    parser.add_argument("--quick", action="store_true", help="a tiny sweep for tests (seconds)")
    parser.add_argument("--scene", metavar="SCENE",
                        help="run one sweep on this scene (a name in problems/ or a TOML path)")
    parser.add_argument("--dimension", type=int, choices=(1, 2, 3),
                        help="problem.dimension for the runs (default: the built-in sweep's, "
                             "else the scene's own)")
    parser.add_argument("--resolutions", nargs="+", metavar="N",
                        help="values of problem.resolution (space or comma separated)")
    parser.add_argument("--kernels", nargs="+", metavar="NAME[:ETA]",
                        help="kernels with their eta, e.g. cubic_spline:1.2; ETA 'default': "
                             "the kernel's default for the dimension (sph kernels); no ETA: "
                             "the scene's kernel.eta, else that default")
    parser.add_argument("--integrators", nargs="+", metavar="SPEC",
                        help="'leapfrog' or 'arkode:METHOD:RTOL', "
                             "e.g. arkode:dormand_prince_5:1e-4")
    parser.add_argument("--repeats", type=int, metavar="R",
                        help="runs per setting; the median wall time is reported (default 3)")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help="passed to every run as sph run --set KEY=VALUE (repeatable)")
    parser.add_argument("--metric", metavar="NAME",
                        help="error for the plots and rankings (default: L1_density if the "
                             "scene's compare reports it, else its first density error)")
    parser.add_argument("--seed", type=int, default=7, help="seed of the run order (default 7)")
    parser.add_argument("--timeout", type=float, default=1800.0, metavar="SECONDS",
                        help="a run taking longer fails (default %(default)g)")
    parser.add_argument("--keep-runs", action="store_true",
                        help="keep each setting's last run folder under OUT/runs/")
    return parser


def make_plan(args):
    """The sweeps to run: [{scene, dimension, resolutions, kernels, integrators, optional}]."""
    if args.repeats is not None and args.repeats < 1:
        raise UsageError("--repeats must be at least 1")
    for item in args.sets:
        key = item.partition("=")[0].strip()
        if "=" not in item or not key:
            raise UsageError(f"--set '{item}' is not KEY=VALUE")
        if key in SWEPT_KEYS:
            raise UsageError(f"--set {key}: the sweep sets this key itself; use --resolutions, "
                             "--dimension, --kernels or --integrators")
    resolutions = [parse_resolution(r) for r in split_list(args.resolutions)] or None
    kernels = [parse_kernel(k) for k in split_list(args.kernels)] or None
    integrators = split_list(args.integrators) or None
    for spec in integrators or []:
        parse_integrator(spec)
    repeats = args.repeats

    if args.quick:
        scenes = [args.scene or QUICK["scene"]]
        resolutions = resolutions or QUICK["resolutions"]
        kernels = kernels or QUICK["kernels"]
        integrators = integrators or QUICK["integrators"]
        repeats = repeats or QUICK["repeats"]
    else:
        scenes = [args.scene] if args.scene else DEFAULT_PLAN
    repeats = repeats or 3

    plan = []
    for scene in scenes:
        builtin = BUILTIN.get(scene, {})
        sweep = {
            "scene": scene,
            "dimension": args.dimension or builtin.get("dimension"),
            "resolutions": resolutions or builtin.get("resolutions"),
            "kernels": kernels or DEFAULT_KERNELS,
            "integrators": [parse_integrator(s) for s in (integrators or builtin.get(
                "integrators", FULL_INTEGRATORS))],
            # A built-in sweep the user did not ask for by name is skipped if its scene is missing.
            "optional": args.scene is None and not args.quick,
        }
        if not sweep["resolutions"]:
            raise UsageError(f"--resolutions is needed for scene '{scene}'")
        plan.append(sweep)
    return plan, repeats


def resolve_default_etas(sph, plan):
    """Replace each NAME:default kernel's eta by the kernel's default for the
    sweep's dimension, from `sph kernels --format json`. Where the dimension is
    the scene's own (not known here), or sph does not know the kernel, the eta
    is left out: the run gets the scene's kernel.eta, else that default, or
    sph's message."""
    defaults = {}
    if any(s["dimension"] and DEFAULT_ETA in dict(s["kernels"]).values() for s in plan):
        result = subprocess.run([sph, "kernels", "--format", "json"], capture_output=True,
                                text=True)
        if result.returncode != 0:
            raise UsageError(f"sph kernels exited {result.returncode}: "
                             f"{last_line(result.stderr)}")
        defaults = {(k["name"], k["dimension"]): float(k["default_eta"])
                    for k in json.loads(result.stdout)}
    for sweep in plan:
        resolved = []
        for name, eta in sweep["kernels"]:
            if eta == DEFAULT_ETA:
                default = defaults.get((name, sweep["dimension"]))
                eta = repr(default) if default is not None else None
            resolved.append((name, eta))
        sweep["kernels"] = resolved


# ---------------------------------------------------------------- settings


def tolerance_text(rtol):
    """1e-05 -> '1e-5', 0.0002 -> '2e-4'."""
    mantissa, _, exponent = f"{float(rtol):e}".partition("e")
    mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa}e{int(exponent)}"


def eta_text(eta):
    """1.0 -> '1.0' (as the kernel tables write it), 1.25 -> '1.25'."""
    eta = float(eta)
    return f"{eta:.1f}" if round(eta, 1) == eta else f"{eta:g}"


def integrator_label(integrator, method, rtol):
    if integrator == "leapfrog":
        return "leapfrog"
    name = SHORT_METHOD.get(method, method or "default method")
    return f"ARKODE {name} rtol {tolerance_text(rtol)}" if rtol else f"ARKODE {name}"


def series_key(row):
    return (row["kernel"], row["eta"], row["integrator"], row["method"], row["rtol"])


def series_label(key):
    kernel, eta, integrator, method, rtol = key
    kernel = kernel if eta is None else f"{kernel} η={eta_text(eta)}"
    return f"{kernel}, {integrator_label(integrator, method, rtol)}"


def setting_label(row):
    return f"{series_label(series_key(row))}, resolution {row['resolution']}"


def make_settings(plan, user_sets):
    settings = []
    for index, sweep in enumerate(plan):
        for resolution in sweep["resolutions"]:
            for k, (kernel, eta) in enumerate(sweep["kernels"]):
                for i, (integrator, method, rtol) in enumerate(sweep["integrators"]):
                    sets = list(user_sets) + [f"problem.resolution={resolution}",
                                              f"kernel.name={kernel}", "output.every=0",
                                              f"integrator.name={integrator}"]
                    if sweep["dimension"]:
                        sets.append(f"problem.dimension={sweep['dimension']}")
                    if eta:
                        sets.append(f"kernel.eta={eta}")
                    if method:
                        sets.append(f"integrator.arkode.method={method}")
                    if rtol:
                        sets.append(f"integrator.arkode.rtol={rtol}")
                    ident = "_".join(str(p) for p in (
                        os.path.splitext(os.path.basename(sweep["scene"]))[0],
                        f"{sweep['dimension'] or 'D'}d", f"r{resolution}", kernel, eta or "eta",
                        integrator, method or "", rtol or "") if p)
                    settings.append({
                        "sweep": index, "rank": (index, k, i, resolution),
                        "id": re.sub(r"[^A-Za-z0-9_.-]", "_", ident),
                        "scene": sweep["scene"], "dimension": sweep["dimension"],
                        "resolution": resolution, "kernel": kernel, "eta": eta,
                        "integrator": integrator, "method": method, "rtol": rtol,
                        "sets": sets, "walls": [], "summary": None, "errors": None,
                        "failure": None,
                    })
    return settings


def set_arguments(setting):
    arguments = []
    for item in setting["sets"]:
        arguments += ["--set", item]
    return arguments


def last_line(text):
    lines = [line.strip() for line in text.strip().splitlines() if line.strip()]
    return lines[-1] if lines else ""


# ---------------------------------------------------------------- running


def dry_run(sph, setting):
    """None if sph accepts the setting, else sph's error message."""
    result = subprocess.run([sph, "run", setting["scene"], "--dry-run"] + set_arguments(setting),
                            capture_output=True, text=True)
    if result.returncode == 0:
        return None
    return last_line(result.stderr) or f"sph run --dry-run exited {result.returncode}"


def final_snapshot(folder):
    found = []
    for name in os.listdir(folder):
        m = re.fullmatch(r"snapshot_(\d+)\.h5", name)
        if m:
            found.append((int(m.group(1)), name))
    return os.path.join(folder, max(found)[1]) if found else None


def run_once(sph, setting, folder, timeout):
    """One run: (summary, None) or (None, message)."""
    command = [sph, "run", setting["scene"], "--out", folder, "--overwrite", "--quiet"]
    command += set_arguments(setting)
    try:
        result = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, f"sph run timed out after {timeout:g} s"
    if result.returncode != 0:
        return None, f"sph run exited {result.returncode}: {last_line(result.stderr)}"
    try:
        with open(os.path.join(folder, "summary.json")) as f:
            return json.load(f), None
    except (OSError, ValueError) as e:
        return None, f"unreadable summary.json: {e}"


def compare(sph, folder, summary):
    """The final snapshot's errors against the exact solution: (errors, None) or (None, message)."""
    snapshot = final_snapshot(folder)
    if snapshot is None:
        return None, "the run wrote no snapshot"
    result = subprocess.run([sph, "compare", snapshot, "--format", "json"],
                            capture_output=True, text=True)
    if result.returncode == 3:
        return None, "the scene has no exact solution (sph compare exited 3)"
    if result.returncode != 0:
        return None, f"sph compare exited {result.returncode}: {last_line(result.stderr)}"
    try:
        report = json.loads(result.stdout)
    except ValueError as e:
        return None, f"sph compare printed no JSON: {e}"
    end = float(summary.get("end_time", float("nan")))
    at = float(report.get("time", float("nan")))
    if not abs(at - end) <= 1e-9 * max(1.0, abs(end)):
        return None, f"the final snapshot is at t = {at:g}, not at the end time {end:g}"
    errors = report.get("errors") or {}
    if not errors:
        return None, "sph compare reported no errors"
    return errors, None


def run_sweeps(args, plan, repeats):
    settings = make_settings(plan, args.sets)
    runs_dir = os.path.join(args.out, "runs")
    os.makedirs(runs_dir, exist_ok=True)

    skipped = []
    missing = set()
    for setting in settings:
        if setting["scene"] in missing:
            continue
        message = dry_run(args.sph, setting)
        if message is None:
            continue
        if message.startswith("error: no scene "):
            sweep = plan[setting["sweep"]]
            if not sweep["optional"]:
                raise UsageError(message.removeprefix("error: "))
            warn(f"skipping the {sweep['scene']} sweep: {message.removeprefix('error: ')} "
                 f"(it runs once the scene exists, or with --scene {sweep['scene']})")
            missing.add(setting["scene"])
            skipped.append(sweep["scene"])
        else:
            setting["failure"] = f"rejected by sph: {message.removeprefix('error: ')}"
    settings = [s for s in settings if s["scene"] not in missing]
    if not settings:
        raise UsageError("nothing to run")

    rng = random.Random(args.seed)
    total = sum(1 for s in settings if s["failure"] is None) * repeats
    done = 0
    started = time.monotonic()
    for repeat in range(repeats):
        order = [s for s in settings if s["failure"] is None]
        rng.shuffle(order)
        for setting in order:
            done += 1
            folder = os.path.join(runs_dir, setting["id"])
            summary, message = run_once(args.sph, setting, folder, args.timeout)
            if summary is not None and setting["errors"] is None:
                setting["errors"], message = compare(args.sph, folder, summary)
            if summary is not None and message is None:
                setting["summary"] = setting["summary"] or summary
                setting["walls"].append(float(summary["wall_seconds"]))
                metric = args.metric or "L1_density"
                error = setting["errors"].get(metric)
                note = f"{summary['wall_seconds']:.3g} s" + (
                    f", {metric} {error:.3e}" if isinstance(error, (int, float)) else "")
            else:
                setting["failure"] = f"repeat {repeat + 1}: {message}"
                note = f"FAILED: {message}"
            say(f"[{done}/{total}] repeat {repeat + 1}/{repeats}  {setting['scene']} "
                f"{setting_label(public_row(setting))}: {note}")
            if not args.keep_runs:
                shutil.rmtree(folder, ignore_errors=True)
    if not args.keep_runs:
        shutil.rmtree(runs_dir, ignore_errors=True)
    return settings, skipped, time.monotonic() - started


# ---------------------------------------------------------------- results


def number(value):
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def public_row(setting):
    """The CSV row of a setting (numbers as numbers, absent values as None)."""
    summary = setting["summary"] or {}
    counters = summary.get("counters", {})
    errors = setting["errors"] or {}
    walls = setting["walls"]
    row = {
        "sweep": setting["sweep"],
        "rank": setting["rank"],
        "scene": summary.get("scene", os.path.splitext(os.path.basename(setting["scene"]))[0]),
        "dimension": summary.get("dimension", setting["dimension"]),
        "particles": summary.get("particles"),
        "resolution": setting["resolution"],
        "kernel": setting["kernel"],
        "eta": summary.get("eta", float(setting["eta"]) if setting["eta"] else None),
        "integrator": setting["integrator"],
        # Leapfrog has no method or tolerance; the integrator's own settings say which.
        "method": (summary.get("integrator_settings", {}).get("method") or setting["method"])
        if setting["integrator"] != "leapfrog" else None,
        "rtol": (summary.get("integrator_settings", {}).get("rtol") or float(setting["rtol"] or "nan"))
        if setting["integrator"] != "leapfrog" else None,
        "steps": counters.get("steps", summary.get("steps")),
        "rhs_evaluations": counters.get("rhs_evaluations"),
        "wall_seconds": statistics.median(walls) if walls else None,
        "energy_error": summary.get("energy_error"),
        "repeats": len(walls),
        "wall_seconds_min": min(walls) if walls else None,
        "wall_seconds_max": max(walls) if walls else None,
        "status": "failed" if setting["failure"] else "ok",
        "message": setting["failure"] or "",
        "errors": {k: number(v) for k, v in errors.items()},
    }
    for key in ("L1_density", "L1_velocity", "L1_pressure"):
        row[key] = row["errors"].get(key)
    return row


def csv_text(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    return str(value)


def sort_rows(rows):
    return sorted(rows, key=lambda row: row["rank"])


def write_csv(path, rows):
    extra = []
    for row in rows:
        for key in row["errors"]:
            if key not in COLUMNS and key not in extra:
                extra.append(key)
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS + extra + TAIL_COLUMNS)
        for row in rows:
            values = [row.get(c) for c in COLUMNS] + [row["errors"].get(c) for c in extra]
            values += [row.get(c) for c in TAIL_COLUMNS]
            writer.writerow([csv_text(v) for v in values])


def choose_metric(requested, rows):
    names = []
    for row in rows:
        names += [k for k in row["errors"] if k not in names]
    if requested:
        return requested
    if "L1_density" in names:
        return "L1_density"
    return next((n for n in names if "density" in n), names[0] if names else "L1_density")


def finite_positive(value):
    return value is not None and math.isfinite(value) and value > 0


def size(row, metric):
    """The magnitude of an error: some (a shock radius error) are signed."""
    value = row["errors"].get(metric)
    return None if value is None else abs(value)


def usable(rows, metric):
    return [r for r in rows if r["status"] == "ok" and finite_positive(r["wall_seconds"])
            and finite_positive(size(r, metric))]


def pareto_front(rows, metric):
    """The settings no other beats in both wall time and error, fastest first."""
    front, best = [], math.inf
    for row in sorted(usable(rows, metric), key=lambda r: (r["wall_seconds"], size(r, metric))):
        if size(row, metric) < best:
            front.append(row)
            best = size(row, metric)
    return front


def series_of(rows):
    series = {}
    for row in rows:
        series.setdefault(series_key(row), []).append(row)
    return series


def convergence_order(rows, metric):
    """p in error ~ N^-p, the least-squares slope of log error against log N."""
    points = [(r["particles"], size(r, metric)) for r in usable(rows, metric) if r["particles"]]
    if len({n for n, _ in points}) < 2:
        return None
    x = np.log([n for n, _ in points])
    y = np.log([e for _, e in points])
    return -float(np.polyfit(x, y, 1)[0])


def levels_between(low, high, most=6):
    """Round values (1, 2, 5 per decade) in [low, high], thinned to at most `most`."""
    if not (finite_positive(low) and finite_positive(high)):
        return []
    values = []
    for decade in range(math.floor(math.log10(low)) - 1, math.ceil(math.log10(high)) + 1):
        for mantissa in (1, 2, 5):
            value = mantissa * 10.0 ** decade
            if low * (1 - 1e-12) <= value <= high * (1 + 1e-12):
                values.append(float(f"{value:.3g}"))
    if len(values) < 2:
        values = sorted({float(f"{v:.3g}") for v in np.geomspace(low, high, 4)})
    while len(values) > most:
        values = values[::2] if values[-1] in values[::2] else values[1::2]
    return values


def fastest_per_level(rows, metric, levels):
    out = []
    for level in sorted(levels, reverse=True):
        reach = [r for r in usable(rows, metric) if size(r, metric) <= level]
        out.append((level, min(reach, key=lambda r: r["wall_seconds"]) if reach else None))
    return out


def best_per_budget(rows, metric, budgets):
    out = []
    for budget in sorted(budgets):
        within = [r for r in usable(rows, metric) if r["wall_seconds"] <= budget]
        out.append((budget, min(within, key=lambda r: size(r, metric)) if within else None))
    return out


# ---------------------------------------------------------------- report


def fmt(value, style=".3g"):
    if value is None:
        return "–"
    if isinstance(value, int) and not isinstance(value, bool) and style == ".3g":
        return str(value)
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return format(value, style) if isinstance(value, (int, float)) else str(value)


def table(header, lines):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in line) + " |" for line in lines]
    return out


def sph_version(sph):
    """'sph 0.1.0 (git c6a4561a3a35)': the first line of `sph --version` and the
    revision from its 'git_revision:' line (the other lines would break the list)."""
    try:
        result = subprocess.run([sph, "--version"], capture_output=True, text=True)
    except OSError:
        return "unknown"
    lines = result.stdout.strip().splitlines()
    if not lines:
        return "unknown"
    revision = next((line.partition(":")[2].strip() for line in lines[1:]
                     if line.startswith("git_revision:")), "")
    return lines[0].strip() + (f" (git {revision[:12]})" if revision else "")


def sweep_title(rows, sweep):
    dimension = rows[0]["dimension"] if rows else sweep["dimension"]
    return f"{rows[0]['scene'] if rows else sweep['scene']}, {dimension}D"


def shown_metrics(metric, rows):
    """The ranking metric, the L1 errors, and the scene's other errors except the
    normalised copies (*_relative) and the exact values (*_exact)."""
    names = []
    for row in rows:
        names += [k for k in row["errors"] if k not in names]
    shown = [metric] + [m for m in ("L1_density", "L1_velocity", "L1_pressure")
                        if m in names and m != metric]
    shown += [m for m in names if m not in shown and not m.endswith(("_relative", "_exact"))]
    return shown


def write_markdown(path, args, plan, repeats, rows, skipped, elapsed):
    threads = os.environ.get("OMP_NUM_THREADS")
    lines = [
        "# What accuracy costs: results of tools/accuracy_cost", "",
        f"- Command: `{' '.join([TOOL] + sys.argv[1:])}`",
        f"- When: {time.strftime('%Y-%m-%d %H:%M %Z')}, on {platform.node()} "
        f"({os.cpu_count()} logical CPUs), {sph_version(args.sph)}",
        "- OMP_NUM_THREADS: " + (f"{threads}" if threads else
                                 "unset (OpenMP's default: one thread per logical CPU)"),
        f"- Repeats: {repeats} per setting, interleaved (settings shuffled with seed "
        f"{args.seed} inside each repeat); wall time = median of the repeats, measured "
        "inside sph (summary.json wall_seconds), one final snapshot written per run",
        f"- Sweep time: {elapsed:.0f} s for {sum(r['repeats'] for r in rows)} runs",
        "- Errors: `sph compare` on the final snapshot; L1_x = mean |x - exact| over the "
        "particles of the measured region (not normalised); energy_error = relative change of "
        "the total energy (summary.json)",
    ]
    if args.sets:
        lines.append("- Passed to every run: " + ", ".join(f"`--set {s}`" for s in args.sets))
    for scene in skipped:
        lines.append(f"- Skipped: the {scene} sweep (no scene '{scene}' yet)")
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        lines.append(f"- **{len(failed)} setting(s) failed**, listed under each sweep")
    lines.append("")

    for index, sweep in enumerate(plan):
        sweep_rows = [r for r in rows if r["sweep"] == index]
        if not sweep_rows:
            continue
        metric = sweep["metric"]
        ok = usable(sweep_rows, metric)
        lines += [f"## {sweep_title(sweep_rows, sweep)}", "",
                  f"Ranked by {metric}. A setting is a kernel with its eta, an integrator and "
                  "a resolution.", ""]
        if ok:
            errors = [size(r, metric) for r in ok]
            walls = [r["wall_seconds"] for r in ok]
            lines += ["### Fastest setting per error level", "",
                      f"For each level, the setting with the least wall time whose {metric} "
                      "is at most the level.", ""]
            lines += table(["level", "fastest setting", "particles", "wall s", metric], [
                (fmt(level), setting_label(r) if r else "none reaches it",
                 fmt(r["particles"]) if r else "", fmt(r["wall_seconds"]) if r else "",
                 fmt(size(r, metric), ".3e") if r else "")
                for level, r in fastest_per_level(ok, metric,
                                                  levels_between(min(errors), max(errors)))])
            lines += ["", "### Best setting per time budget", "",
                      f"For each budget, the setting with the lowest {metric} whose wall time "
                      "is within it.", ""]
            lines += table(["budget s", "best setting", "particles", "wall s", metric], [
                (fmt(budget), setting_label(r) if r else "none fits",
                 fmt(r["particles"]) if r else "", fmt(r["wall_seconds"]) if r else "",
                 fmt(size(r, metric), ".3e") if r else "")
                for budget, r in best_per_budget(ok, metric,
                                                 levels_between(min(walls), max(walls)))])
            lines += ["", "### Pareto front", "",
                      "No other setting is both faster and more accurate.", ""]
            lines += table(["setting", "particles", "wall s", metric, "rhs evaluations"], [
                (setting_label(r), fmt(r["particles"]), fmt(r["wall_seconds"]),
                 fmt(size(r, metric), ".3e"), fmt(r["rhs_evaluations"]))
                for r in pareto_front(ok, metric)])

        shown = shown_metrics(metric, sweep_rows)
        fitted = [m for m in shown if m.startswith("L1") or "error" in m]
        dimension = sweep_rows[0]["dimension"]
        lines += ["", "### Convergence orders", "",
                  "p in |error| ∝ N^-p: the least-squares slope of log |error| against log N, "
                  "N the particle count"
                  + (f" (in {dimension}D, N ∝ h^-{dimension}, so |error| ∝ h^({dimension}p))"
                     if dimension not in (None, 1) else "") + ".", ""]
        lines += table(["series"] + [f"p({m})" for m in fitted] + ["particles"], [
            [series_label(key)] + [fmt(convergence_order(series, m), ".2f") for m in fitted]
            + [" ".join(str(r["particles"]) for r in series if r["particles"])]
            for key, series in series_of(sweep_rows).items()])

        lines += ["", "### All settings", "",
                  "Wall time: median (min–max) of the repeats. Every error sph compare "
                  "reports is in results.csv.", ""]
        lines += table(["kernel", "eta", "integrator", "resolution", "particles", "steps",
                        "rhs evals", "wall s"] + shown + ["energy error", "status"], [
            [r["kernel"], eta_text(r["eta"]) if r["eta"] is not None else "–",
             integrator_label(r["integrator"], r["method"], r["rtol"]), r["resolution"],
             fmt(r["particles"]), fmt(r["steps"]), fmt(r["rhs_evaluations"]),
             f"{fmt(r['wall_seconds'])} "
             f"({fmt(r['wall_seconds_min'])}–{fmt(r['wall_seconds_max'])})"]
            + [fmt(r["errors"].get(m), ".3e") for m in shown]
            + [fmt(r["energy_error"], ".2e"),
               r["status"] if r["status"] == "ok" else f"**failed**: {r['message']}"]
            for r in sweep_rows])
        lines.append("")
    with open(path, "w") as f:
        f.write("\n".join(lines))


# ---------------------------------------------------------------- plots


def series_styles(keys):
    """A colour per kernel and a marker per integrator setting: the legend then
    needs one entry per kernel and one per integrator, not one per series."""
    kernels, integrators = [], []
    for key in keys:
        if key[:2] not in kernels:
            kernels.append(key[:2])
        if key[2:] not in integrators:
            integrators.append(key[2:])
    colours = plt.get_cmap("tab10").colors
    styles = {}
    for key in keys:
        leapfrog = key[2] == "leapfrog"
        styles[key] = {"color": colours[kernels.index(key[:2]) % len(colours)],
                       "marker": INTEGRATOR_MARKERS[integrators.index(key[2:])
                                                    % len(INTEGRATOR_MARKERS)],
                       "linewidth": 1.8 if leapfrog else 0.8,
                       "linestyle": "-" if leapfrog else "--"}
    return styles


def kernel_label(key):
    return key[0] if key[1] is None else f"{key[0]} η={eta_text(key[1])}"


def add_legends(ax, keys, styles, kernel_notes=None, extra=()):
    """Two legends beside the axes: kernels by colour, integrators by marker
    (plus `extra` handles such as the Pareto front)."""
    from matplotlib.lines import Line2D
    kernel_handles, integrator_handles, seen = [], [], set()
    for key in keys:
        if key[:2] not in seen:
            seen.add(key[:2])
            note = (kernel_notes or {}).get(key[:2])
            kernel_handles.append(Line2D([], [], color=styles[key]["color"], linewidth=2.5,
                                         label=kernel_label(key) + (f" ({note})" if note else "")))
    seen = set()
    for key in keys:
        if key[2:] not in seen:
            seen.add(key[2:])
            integrator_handles.append(Line2D(
                [], [], color="dimgrey", marker=styles[key]["marker"], markersize=7,
                linestyle=styles[key]["linestyle"], linewidth=styles[key]["linewidth"],
                label=integrator_label(*key[2:])))
    first = ax.legend(handles=kernel_handles, title="kernel (colour)", loc="upper left",
                      bbox_to_anchor=(1.01, 1.0), fontsize=8, title_fontsize=8, frameon=False)
    ax.add_artist(first)
    # add_artist clips to the axes, which would crop this legend out of the
    # tight bounding box of the saved figure (long labels were cut off).
    first.set_clip_on(False)
    ax.legend(handles=integrator_handles + list(extra), title="integrator (marker)",
              loc="upper left", bbox_to_anchor=(1.01, 0.55), fontsize=8, title_fontsize=8,
              frameon=False)


def finish_axes(ax):
    # Log axes labelled at 1, 2, 3 and 5 per decade: the data span only one or two decades.
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(ticker.LogLocator(base=10, subs=(1.0, 2.0, 3.0, 5.0)))
        axis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(ticker.NullFormatter())
    ax.grid(True, which="both", alpha=0.3)
    if not ax.get_lines():
        ax.text(0.5, 0.5, "no successful runs", transform=ax.transAxes, ha="center")


def sweeps_with_rows(plan, rows):
    return [(sweep, [r for r in rows if r["sweep"] == i]) for i, sweep in enumerate(plan)
            if any(r["sweep"] == i for r in rows)]


def plot_work_precision(path, plan, rows):
    panels = sweeps_with_rows(plan, rows)
    fig, axes = plt.subplots(len(panels), 1, figsize=(12, 6.5 * len(panels)), squeeze=False)
    for ax, (sweep, sweep_rows) in zip(axes[:, 0], panels):
        metric = sweep["metric"]
        series = series_of(sweep_rows)
        styles = series_styles(list(series))
        for key, members in series.items():
            points = sorted(usable(members, metric), key=lambda r: r["particles"] or 0)
            if not points:
                continue
            ax.plot([r["wall_seconds"] for r in points], [size(r, metric) for r in points],
                    markersize=6, alpha=0.9, markeredgecolor="black", markeredgewidth=0.4,
                    **styles[key])
        front = pareto_front(sweep_rows, metric)
        extra = []
        if front:
            walls = [r["wall_seconds"] for r in front]
            errors = [size(r, metric) for r in front]
            extra = ax.plot(walls + [max(r["wall_seconds"] for r in usable(sweep_rows, metric))],
                            errors + [errors[-1]], drawstyle="steps-post", color="black",
                            linewidth=1.6, linestyle="--", label="Pareto front", zorder=0)
            ax.scatter(walls, errors, s=120, facecolors="none", edgecolors="black",
                       linewidths=1.2, zorder=3)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time per run, s (median of repeats)")
        ax.set_ylabel(f"{metric} at the end time")
        ax.set_title(f"Work-precision: {sweep_title(sweep_rows, sweep)} (points along a line: "
                     "increasing resolution; circled: Pareto-optimal)")
        finish_axes(ax)
        add_legends(ax, list(series), styles, extra=extra)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")  # the legends sit outside the axes
    plt.close(fig)


def plot_convergence(path, plan, rows):
    panels = sweeps_with_rows(plan, rows)
    fig, axes = plt.subplots(len(panels), 1, figsize=(12, 6.5 * len(panels)), squeeze=False)
    for ax, (sweep, sweep_rows) in zip(axes[:, 0], panels):
        metric = sweep["metric"]
        series = series_of(sweep_rows)
        styles = series_styles(list(series))
        orders = {}
        for key, members in series.items():
            points = sorted(usable(members, metric), key=lambda r: r["particles"] or 0)
            if not points:
                continue
            order = convergence_order(members, metric)
            if order is not None:
                orders.setdefault(key[:2], []).append(order)
            ax.plot([r["particles"] for r in points], [size(r, metric) for r in points],
                    markersize=6, alpha=0.9, markeredgecolor="black", markeredgewidth=0.4,
                    **styles[key])
        ax.set_xscale("log")
        ax.set_yscale("log")
        ok = usable(sweep_rows, metric)
        if ok:
            # A guide of slope -1 (first order in N) through the median error at the smallest N.
            n0 = min(r["particles"] for r in ok)
            e0 = statistics.median(size(r, metric) for r in ok if r["particles"] == n0)
            n = np.array([n0, max(r["particles"] for r in ok)], dtype=float)
            guide = ax.plot(n, e0 * 1.25 * n0 / n, color="grey", linestyle=":", linewidth=1.2,
                            label="guide: error ∝ N^-1")
        ax.set_xlabel("particles N")
        ax.set_ylabel(f"{metric} at the end time")
        ax.set_title(f"Convergence: {sweep_title(sweep_rows, sweep)}; legend: fitted p in "
                     f"{metric} ∝ N^-p over the integrators")
        finish_axes(ax)
        notes = {k: f"p = {min(v):.2f}" + (f"–{max(v):.2f}" if max(v) - min(v) >= 0.005 else "")
                 for k, v in orders.items()}
        add_legends(ax, list(series), styles, notes, extra=guide if ok else [])
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")  # the legends sit outside the axes
    plt.close(fig)


# ---------------------------------------------------------------- main


def main(argv):
    args = build_parser().parse_args(argv)
    try:
        if not (os.path.isfile(args.sph) and os.access(args.sph, os.X_OK)):
            raise UsageError(f"no sph binary at {args.sph} (build it, or pass --sph PATH)")
        plan, repeats = make_plan(args)
        resolve_default_etas(args.sph, plan)
        os.makedirs(args.out, exist_ok=True)
        settings, skipped, elapsed = run_sweeps(args, plan, repeats)
    except UsageError as e:
        warn(f"error: {e}")
        return 2
    rows = sort_rows([public_row(s) for s in settings])
    for index, sweep in enumerate(plan):
        sweep["metric"] = choose_metric(args.metric, [r for r in rows if r["sweep"] == index])

    paths = {name: os.path.join(args.out, name) for name in
             ("results.csv", "results.md", "work_precision.png", "convergence.png")}
    write_csv(paths["results.csv"], rows)
    write_markdown(paths["results.md"], args, plan, repeats, rows, skipped, elapsed)
    plot_work_precision(paths["work_precision.png"], plan, rows)
    plot_convergence(paths["convergence.png"], plan, rows)

    for index, sweep in enumerate(plan):
        sweep_rows = [r for r in rows if r["sweep"] == index]
        if not sweep_rows:
            continue
        say(f"\n{sweep_title(sweep_rows, sweep)}: convergence order p of {sweep['metric']} ~ N^-p")
        for key, members in series_of(sweep_rows).items():
            order = convergence_order(members, sweep["metric"])
            say(f"  {series_label(key):60s} p = {fmt(order, '.2f')}")
        say("  Pareto front (fastest first):")
        for r in pareto_front(sweep_rows, sweep["metric"]):
            say(f"    {setting_label(r):70s} {r['wall_seconds']:.3g} s  "
                f"{r['errors'][sweep['metric']]:.3e}")
    say("\nWrote " + ", ".join(paths.values()))
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        warn(f"{len(failed)} of {len(rows)} settings failed (status 'failed' in "
             f"{paths['results.csv']}):")
        for r in failed:
            warn(f"  {r['scene']} {setting_label(r)}: {r['message']}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
