"""Scenarios: the thesis' navigation scenarios and a warehouse, as checked files (``specs/scenarios/*.json``).

``load("prp")`` gives an :class:`~scenarios.catalogue.Entry` (the checked :class:`ScenarioFile`, its
organisation); ``entry.scenario.to_world()`` is what the world process loads.
"""

from scenarios.catalogue import SCENARIO_DIR, Entry, discover, load, load_file
from scenarios.model import Problem, ScenarioError, ScenarioFile

__all__ = ["SCENARIO_DIR", "Entry", "Problem", "ScenarioError", "ScenarioFile", "discover", "load", "load_file"]
