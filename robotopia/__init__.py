"""Robotopia, the application: the ``robotopia`` command that runs scenarios on the agent platform.

The layers, bottom up: ``control`` (pure laws and planners), ``agents`` (the agent platform),
``institution`` (the organisation's managers), ``world`` (the simulator), ``robot`` (the robot agent),
``scenarios`` (scenario files and the runner); ``robotopia`` composes them into one command line.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("robotopia")
except PackageNotFoundError:  # a source checkout that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
