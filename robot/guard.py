"""The robot's collision guard: the last word on its forward speed, whatever controller drives.

A thin shell over :func:`control.safety.admissible_speed` that says, from what the robot perceives,
which gap it keeps to what:

* obstacles, people and walls: ``GUARD_GAP`` (people extrapolated at their perceived velocity);
* other robots, whose heading is not perceived and are taken as standing: ``GUARD_ROBOT_GAP``, more
  than both moving one step (``2 v_max dt``, 0.1 m at 1 m/s and 20 Hz), so two guarded robots never
  touch;
* other robots while it drives a path the Supervisor authorised (``supervised``): the safety radius
  ``r_s`` between centres plus ``GUARD_SUPERVISED_MARGIN`` (``2 v_max dt``: the other's step, and the
  creep of sliding along the boundary on arcs the straight look-ahead does not see; 0.06 m measured
  down to 0.004 m left in a warehouse run)::

      gap_j = max(GUARD_ROBOT_GAP, r_s - R - R_j + margin)

  The Supervisor's schedule keeps granted paths ``2 r_s`` apart *if every robot keeps to its
  timing*; one that falls behind (braked for a person, held at a corner) is where the later grants
  assumed it gone. The robot on time then waits for it instead of running into it.

It only slows, never steers: a robot already closer may always move away or turn on the spot.
"""

from __future__ import annotations

from control.safety import admissible_speed
from world.models import Perception

__all__ = ["GUARD_GAP", "GUARD_HORIZON_S", "GUARD_ROBOT_GAP", "GUARD_SUPERVISED_MARGIN", "guarded_speed"]

GUARD_GAP = 0.05
GUARD_ROBOT_GAP = 0.12
GUARD_HORIZON_S = 0.1
GUARD_SUPERVISED_MARGIN = 0.1


def guarded_speed(p: Perception, v: float, *, radius: float, supervised: bool = False,
                  safety_radius: float = 0.7, supervised_margin: float = GUARD_SUPERVISED_MARGIN) -> float:
    """The largest admissible forward speed in ``[0, v]`` for the robot perceiving ``p`` (see the module).
    ``supervised_margin``: what a supervised robot keeps beyond the safety radius (0 under joint
    coordination, whose plan itself keeps a margin: the guard must not stop what the plan allows)."""
    if v == 0.0 or not (p.obstacles or p.robots or p.walls):
        return v
    discs = [(o.x, o.y, o.radius) for o in p.obstacles] + [(r.x, r.y, r.radius) for r in p.robots]
    velocities = [(o.vx, o.vy) for o in p.obstacles] + [(0.0, 0.0)] * len(p.robots)
    if supervised:
        robot_gaps = [max(GUARD_ROBOT_GAP, safety_radius - radius - r.radius + supervised_margin)
                      for r in p.robots]
    else:
        robot_gaps = [GUARD_ROBOT_GAP] * len(p.robots)
    return admissible_speed((p.x, p.y, p.theta), v, radius=radius, horizon=GUARD_HORIZON_S, min_gap=GUARD_GAP,
                            discs=discs, disc_velocities=velocities,
                            disc_gaps=[GUARD_GAP] * len(p.obstacles) + robot_gaps,
                            walls=[(w.x, w.y) for w in p.walls])
