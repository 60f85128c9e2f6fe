"""The Rerun stream of a world: batched entities on the simulation-time timeline ``sim``.

One entity holds all N robots (never one entity per robot), so that a frame
costs a handful of log calls whatever N is. Each :class:`Recorder` has its own
``RecordingStream`` (not Rerun's global one), so worlds and tests never mix.

Entities:

* ``world/robots``            Points2D: centres, body radii, labels ``name`` or ``name: controller``, colour by
                              controller (what the robot publishes on ``world/mode``)
* ``world/robots/headings``   Arrows2D: heading of every robot (length = 2 x radius)
* ``world/robots/safety``     Ellipses2D: safety discs (``safety_radius``)
* ``world/obstacles/known``   Points2D: discs on the scenario's map (grey)
* ``world/obstacles/unexpected`` Points2D: discs added at run time (orange)
* ``world/walls``             LineStrips2D (static)
* ``world/paths``             LineStrips2D: planned paths, labelled by robot
* ``world/conflicts``         Points2D: conflicts reported on the bus (red)
"""

from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np
import rerun as rr

from world.core import World

TIMELINE = "sim"
KNOWN = (150, 150, 150)
UNEXPECTED = (255, 140, 0)
CONFLICT = (220, 30, 30)


def controller_colour(controller: str | None) -> tuple[int, int, int]:
    """A stable colour per controller name (the same controller looks the same in every run)."""
    if not controller:
        return (60, 120, 220)
    h = zlib.crc32(controller.encode())
    return (64 + h % 192, 64 + (h >> 8) % 192, 64 + (h >> 16) % 192)


class Recorder:
    """Logs a :class:`World` frame by frame to an ``.rrd`` file, a spawned viewer or a viewer's URL."""

    def __init__(self, run_id: str, *, rrd: Path | None = None, viewer: bool = False, url: str | None = None,
                 safety_radius: float = 0.35):
        self.stream = rr.RecordingStream("robotopia_world", recording_id=run_id)
        if url is not None:
            self.stream.connect_grpc(url)
        elif viewer:
            self.stream.spawn()
        else:
            if rrd is None:
                raise ValueError("a recorder needs an .rrd path, a viewer or a URL")
            rrd.parent.mkdir(parents=True, exist_ok=True)
            self.stream.save(rrd)
        self.safety_radius = safety_radius
        self._walls_logged = False

    def log(self, world: World, *, paths: dict[str, list[tuple[float, float]]] | None = None,
            controllers: dict[str, str] | None = None,
            conflicts: list[tuple[float, float, float]] | None = None) -> None:
        """One frame at ``world.t``."""
        s = self.stream
        if not self._walls_logged and world.walls:
            strips = [[(w.x0, w.y0), (w.x1, w.y1)] for w in world.walls]
            s.log("world/walls", rr.LineStrips2D(strips, colors=KNOWN), static=True)
            self._walls_logged = True
        s.set_time(TIMELINE, duration=world.t)
        controllers = controllers or {}
        xy = world.pose[:, :2]
        theta = world.pose[:, 2]
        labels = [f"{n}: {controllers[n]}" if n in controllers else n for n in world.names]
        colours = [controller_colour(controllers.get(n)) for n in world.names]
        s.log("world/robots", rr.Points2D(xy, radii=world.radius, labels=labels, colors=colours))
        heading = np.stack((np.cos(theta), np.sin(theta)), axis=1) * (2.0 * world.radius)[:, None]
        s.log("world/robots/headings", rr.Arrows2D(origins=xy, vectors=heading))
        s.log("world/robots/safety", rr.Ellipses2D(centers=xy, half_sizes=np.full_like(xy, self.safety_radius),
                                                   colors=(60, 120, 220, 80)))
        discs = list(world.discs.values())
        for known, entity, colour in ((True, "world/obstacles/known", KNOWN),
                                      (False, "world/obstacles/unexpected", UNEXPECTED)):
            chosen = [d for d in discs if d.known == known]
            s.log(entity, rr.Points2D([(d.x, d.y) for d in chosen], radii=[d.radius for d in chosen],
                                      labels=[d.id for d in chosen], colors=colour))
        if paths is not None:
            drawn = {name: points for name, points in paths.items() if len(points) >= 2}
            s.log("world/paths", rr.LineStrips2D(list(drawn.values()), labels=list(drawn),
                                                 colors=[controller_colour(controllers.get(n)) for n in drawn]))
        if conflicts is not None:
            s.log("world/conflicts", rr.Points2D([(x, y) for x, y, _ in conflicts],
                                                 radii=[r for _, _, r in conflicts], colors=CONFLICT))

    def close(self) -> None:
        self.stream.flush()
        self.stream.disconnect()
