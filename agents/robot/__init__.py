"""The robot agent (:class:`RobotAgent`) and its pure control cores (the drivers)."""

from agents.robot.agent import RobotAgent
from agents.robot.reactive import ReactiveDriver

__all__ = ["ReactiveDriver", "RobotAgent"]
