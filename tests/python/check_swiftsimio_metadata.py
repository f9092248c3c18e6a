#!/usr/bin/env python3
"""Check a snapshot's metadata the way swiftsimio reads it.

Usage: check_swiftsimio_metadata.py SNAPSHOT

swiftsimio is not a Debian package, so this reads the file with h5py exactly
as swiftsimio 8.0 (swiftsimio/reader.py: SWIFTUnits, SWIFTMetadata,
SWIFTParticleTypeMetadata) and 9.0 (swiftsimio/metadata/field/attr_reader.py)
do, and fails where they would fail or would get a wrong answer:

- Units: every attribute must be one of the five unit names swiftsimio knows
  (it raises KeyError on any other), each a 1-element array (value[0]).
- Header: Time, Dimension, Redshift and Scale-factor as 1-element arrays,
  BoxSize and NumPart_ThisFile as arrays; strings decode; SnapshotDate parses
  with swiftsimio's format "%H:%M:%S %Y-%m-%d %Z".
- Code: the strings its code_info, compiler_info and library_info decode.
- HydroScheme: the "Adiabatic index" it takes for gas_gamma.
- Every PartType0 dataset: the unit exponents "U_M exponent" ... "U_T
  exponent" and "a-scale exponent" as 1-element arrays, "Description" and
  "Lossy compression filter" as byte strings (it calls .decode), and the
  physical/comoving flags of 9.0; the snake_case field names unique.
- The units of the main fields, built as swiftsimio builds them (products of
  base-unit powers), against their dimensions.
- Smoothing lengths: SmoothingLengths is SWIFT's h, whose support radius is
  gamma*h with SWIFT's kernel_gamma (src/kernel_hydro.h) for the kernel and
  dimension; SmoothingLength is that support radius; CodeSmoothingLengths
  times H is that support radius too.

If swiftsimio itself is importable, it also loads the file and reads fields.
Exit status: 0 all as swiftsimio needs; 1 a problem (printed); 77 (printing
the reason) when h5py or numpy cannot be imported.
"""
import re
import sys
from datetime import datetime

from checks import require

UNIT_NAMES = ["Unit mass in cgs (U_M)", "Unit length in cgs (U_L)", "Unit time in cgs (U_t)",
              "Unit current in cgs (U_I)", "Unit temperature in cgs (U_T)"]
SINGLE_VALUES = ["Time", "Dimension", "Redshift", "Scale-factor"]
HEADER_STRINGS = ["RunName", "OutputType", "SnapshotDate"]
CODE_STRINGS = ["Code", "Git Branch", "Git Revision", "Git Date", "Compiler Name",
                "Compiler Version", "MPI library", "FFTW library version",
                "GSL library version", "HDF5 library version"]
EXPONENTS = ["U_M exponent", "U_L exponent", "U_t exponent", "U_I exponent", "U_T exponent",
             "a-scale exponent"]
FLAGS_V9 = ["Value stored as physical", "Property can be converted to comoving"]

# (mass, length, time) powers each field's unit must have.
DIMENSIONS = {
    "Coordinates": (0, 1, 0),
    "Velocities": (0, 1, -1),
    "Masses": (1, 0, 0),
    "Densities": (1, -3, 0),
    "InternalEnergies": (0, 2, -2),
    "Pressures": (1, -1, -2),
    "SmoothingLengths": (0, 1, 0),
    "SmoothingLength": (0, 1, 0),
    "CodeSmoothingLengths": (0, 1, 0),
    "ParticleIDs": (0, 0, 0),
}

# SWIFT's kernel_gamma = H/h (src/kernel_hydro.h), by kernel and dimension.
SWIFT_KERNEL_GAMMA = {
    ("cubic_spline", 1): 1.732051, ("cubic_spline", 2): 1.778002, ("cubic_spline", 3): 1.825742,
    ("quartic_spline", 1): 1.936492, ("quartic_spline", 2): 1.977173,
    ("quartic_spline", 3): 2.018932,
    ("quintic_spline", 1): 2.121321, ("quintic_spline", 2): 2.158131,
    ("quintic_spline", 3): 2.195775,
    ("wendland_c2", 2): 1.897367, ("wendland_c2", 3): 1.936492,
    ("wendland_c4", 2): 2.171239, ("wendland_c4", 3): 2.207940,
    ("wendland_c6", 2): 2.415230, ("wendland_c6", 3): 2.449490,
}


def snake_case(name):  # swiftsimio's conversion of dataset names to field names
    return re.sub("([a-z0-9])([A-Z])", r"\1_\2", name).lower()


def check(np, f, problems):
    def one_element(attrs, name, where):
        if name not in attrs:
            problems.append(f"{where}/{name} is missing")
            return None
        value = attrs[name]
        if not (isinstance(value, np.ndarray) and value.shape == (1,)):
            problems.append(f"{where}/{name} is {value!r}, not a 1-element array "
                            "(swiftsimio reads value[0])")
            return None
        return value[0]

    def byte_string(attrs, name, where):
        if name not in attrs:
            problems.append(f"{where}/{name} is missing")
            return None
        value = attrs[name]
        if not isinstance(value, bytes):
            problems.append(f"{where}/{name} is {type(value).__name__}, not a fixed-length "
                            "string (swiftsimio calls .decode on it)")
            return None
        return value.decode("utf-8")

    units = f["Units"].attrs
    for name in units:
        if name not in UNIT_NAMES:
            problems.append(f"Units/{name} is not a unit swiftsimio knows (it fails on any "
                            f"attribute but {UNIT_NAMES})")
    for name in UNIT_NAMES:
        one_element(units, name, "Units")

    header = f["Header"].attrs
    values = {name: one_element(header, name, "Header") for name in SINGLE_VALUES}
    for name in ["BoxSize", "NumPart_ThisFile", "MassTable"]:
        if not (isinstance(header.get(name), np.ndarray) and header[name].ndim == 1):
            problems.append(f"Header/{name} is not an array")
    for name in HEADER_STRINGS:
        byte_string(header, name, "Header")
    if isinstance(header.get("SnapshotDate"), bytes):
        try:
            datetime.strptime(header["SnapshotDate"].decode("utf-8"), "%H:%M:%S %Y-%m-%d %Z")
        except ValueError as error:
            problems.append(f"Header/SnapshotDate does not parse as swiftsimio parses it: {error}")
    dimension = int(values["Dimension"]) if values["Dimension"] is not None else 3

    if "Code" not in f:
        problems.append("no Code group (swiftsimio's code_info reads it)")
    else:
        for name in CODE_STRINGS:
            byte_string(f["Code"].attrs, name, "Code")
    hydro = f["HydroScheme"].attrs
    one_element(hydro, "Adiabatic index", "HydroScheme")

    part = f["PartType0"]
    names = [snake_case(key) for key in part.keys()]
    if len(set(names)) != len(names):
        problems.append(f"PartType0 field names collide in snake_case: {sorted(names)}")
    for key in part.keys():
        where = f"PartType0/{key}"
        attrs = part[key].attrs
        powers = {name: one_element(attrs, name, where) for name in EXPONENTS}
        for name in FLAGS_V9:
            one_element(attrs, name, where)
        byte_string(attrs, "Description", where)
        byte_string(attrs, "Lossy compression filter", where)
        if key in DIMENSIONS and None not in powers.values():
            got = (powers["U_M exponent"], powers["U_L exponent"], powers["U_t exponent"])
            if tuple(float(x) for x in got) != tuple(float(x) for x in DIMENSIONS[key]):
                problems.append(f"{where} has unit exponents (M, L, t) = {got}, expected "
                                f"{DIMENSIONS[key]}")
            if powers["U_I exponent"] != 0 or powers["U_T exponent"] != 0:
                problems.append(f"{where} has a current or temperature exponent")
    for key in DIMENSIONS:
        if key not in part:
            problems.append(f"{key} is missing from PartType0")

    kernel = hydro["Kernel function"].decode("utf-8")
    gamma = one_element(hydro, "Kernel gamma", "HydroScheme")
    support_factor = one_element(hydro, "Kernel support factor H", "HydroScheme")
    expected_gamma = SWIFT_KERNEL_GAMMA.get((kernel, dimension))
    if gamma is not None and expected_gamma is not None and abs(gamma / expected_gamma - 1) > 1e-6:
        problems.append(f"HydroScheme/Kernel gamma is {gamma} for {kernel} in {dimension}D; "
                        f"SWIFT's kernel_gamma is {expected_gamma}")
    if gamma is not None and support_factor is not None and all(
            k in part for k in ["SmoothingLengths", "SmoothingLength", "CodeSmoothingLengths"]):
        support = part["SmoothingLength"][...]
        for name, factor in [("SmoothingLengths", gamma), ("CodeSmoothingLengths", support_factor)]:
            scaled = part[name][...] * factor
            worst = float(np.max(np.abs(scaled / support - 1))) if support.size else 0.0
            if worst > 1e-14:
                problems.append(f"PartType0/{name} x {factor} differs from the support radius "
                                f"PartType0/SmoothingLength by {worst:.2e} relative")
    return kernel, dimension, expected_gamma


def load_with_swiftsimio(path, problems):
    try:
        import swiftsimio
    except ImportError:
        return "swiftsimio is not installed: checked the metadata as its reader reads it"
    try:
        data = swiftsimio.load(path)
        n = len(data.gas.densities)
        data.gas.coordinates, data.gas.smoothing_lengths, data.gas.internal_energies
    except Exception as error:
        problems.append(f"swiftsimio {swiftsimio.__version__} failed: {type(error).__name__}: "
                        f"{error}")
        return ""
    return f"swiftsimio {swiftsimio.__version__} loaded {n} gas particles"


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    h5py, np = require("h5py", "numpy")
    problems = []
    with h5py.File(argv[1], "r") as f:
        kernel, dimension, gamma = check(np, f, problems)
    note = load_with_swiftsimio(argv[1], problems)
    for problem in problems:
        print(problem)
    if problems:
        return 1
    print(f"{kernel} {dimension}D (SWIFT kernel_gamma {gamma}): metadata as swiftsimio reads it; "
          f"{note}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
