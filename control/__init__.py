"""Control level of a robot: pure, synchronous numpy code (no I/O, no asyncio).

Modules, one concept each:

* ``unicycle`` -- unicycle kinematics, input bounds, exact integration step.
* ``tracking`` -- time-parameterised ``Trajectory`` and Kanayama's tracking law
  with its Lyapunov function.
* ``potential`` -- potential fields: attraction to a (moving) target and
  reactive repulsion from obstacles.
* ``limit_cycle`` -- limit-cycle (orbital) obstacle avoidance (thesis Annex A).
* ``selection`` -- hierarchical action selection: which controller drives the
  wheels, given the imposed mode and what the sensors see.
* ``geometry`` -- known obstacles (discs, polygons) and exact distances to them.
* ``grid`` -- configuration-space occupancy grids, navigation function, grid A*.
* ``planning`` -- path planning from a start pose to a goal pose.
* ``formation`` -- leader-follower formation and dynamic target allocation.
* ``conflicts`` -- supervisor-side detection and resolution of trajectory
  conflicts between robots.
"""
