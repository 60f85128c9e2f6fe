"""A core :class:`World` measured as a run is: its poses fed to the runner's :class:`scenarios.metrics.Metrics`.

The simulator core measures nothing; separations, clearances, path lengths and contacts are the
runner's, from the poses stream. Tests that drive a core world directly measure it with the same
definition: ``m = Measured(world)`` (the first look is the state as built), then ``m.look()`` after
each ``world.step``, or ``m.step(...)`` for both.
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from scenarios.metrics import Metrics
from scenarios.model import Bounds, Pose, Robot, ScenarioFile
from world.core import Sensing, World
from world.models import Disc, Wall
from world.process import poses_json


def scenario_of(world: World) -> ScenarioFile:
    """The world's robots, discs (static and moving) and walls as a scenario (no border walls)."""
    robots = [Robot(name=n, start=Pose(x=float(p[0]), y=float(p[1]), theta=float(p[2])), radius=float(r))
              for n, p, r in zip(world.names, world.pose, world.radius)]
    discs = [Disc(id=d.id, x=d.x, y=d.y, radius=d.radius, vx=d.vx, vy=d.vy, waypoints=d.waypoints, speed=d.speed,
                  give_way=d.give_way) for d in world.discs.values()]
    walls = [Wall(id=w.id, x0=w.x0, y0=w.y0, x1=w.x1, y1=w.y1) for w in world.walls]
    return ScenarioFile(name="core", title="a core world", organisation="none.xml", mode="distributed",
                        bounds=Bounds(x_min=-1e6, y_min=-1e6, x_max=1e6, y_max=1e6), border_walls=False,
                        robots=robots, obstacles=[d for d in discs if not d.moving],
                        moving=[d for d in discs if d.moving], walls=walls)


class Measured(Metrics):
    """The runner's metrics of ``world``, fed one poses message per look."""

    def __init__(self, world: World):
        super().__init__(scenario_of(world), "core")
        self.world = world
        self.look()

    def look(self) -> None:
        """The poses message the world process would publish now."""
        self.on_message(self.poses_key, poses_json(self.world))

    def step(self, dt: float, v: ArrayLike, omega: ArrayLike) -> Sensing:
        sensing = self.world.step(dt, v, omega)
        self.look()
        return sensing
