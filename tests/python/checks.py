"""Shared by the checks in tests/python/: their exit status for "could not run"."""
import importlib
import sys

SKIP = 77  # the C++ tests report this exit status as a skip, with the printed reason


def require(*names):
    """Import the named modules, or print why not and exit with SKIP."""
    try:
        return [importlib.import_module(name) for name in names]
    except ImportError as error:
        print(f"cannot import {error.name or error} with {sys.executable}")
        sys.exit(SKIP)
