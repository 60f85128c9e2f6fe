"""The data Robotopia reads at run time, shipped as package data.

``*.xml``: the thesis' organisations; ``scenarios/``: the shipped scenarios; ``schema/``: the XSDs the
validator needs; ``examples/moise/``: specifications written for Moise / JaCaMo. :func:`path` finds
them with :mod:`importlib.resources`, so an installed copy works from any directory.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def path(*parts: str) -> Path:
    """A file or folder of this package's data, as a path on the file system."""
    return Path(str(files(__name__).joinpath(*parts)))


__all__ = ["path"]
