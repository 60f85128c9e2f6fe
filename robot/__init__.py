"""The robot agent (:class:`RobotAgent`) and its pure control cores (the drivers)."""

from robot.agent import RobotAgent
from robot.reactive import ReactiveDriver

__all__ = ["ReactiveDriver", "RobotAgent"]
