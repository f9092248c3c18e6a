"""Where the sph binary is, for the tools in a source tree and installed ones."""

import os
import shutil

TOOLS = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(TOOLS)


def default_sph():
    """The build tree's sph, else the one installed with these tools
    (PREFIX/share/sph/tools -> PREFIX/bin/sph), else the one on PATH."""
    for candidate in (os.path.join(REPO, "build", "bin", "sph"),
                      os.path.join(TOOLS, "..", "..", "..", "bin", "sph")):
        if os.path.isfile(candidate) and os.access(candidate, os.X_OK):
            return os.path.normpath(candidate)
    return shutil.which("sph") or os.path.join(REPO, "build", "bin", "sph")
