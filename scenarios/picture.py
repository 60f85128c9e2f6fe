"""A run's picture: the map, its obstacles, every robot's planned and actual path, conflicts and mode switches.

:func:`render` draws the kind of figure of the thesis (figures 7.3-7.13) to a PNG with matplotlib's
Agg canvas (headless; a :class:`matplotlib.figure.Figure` of its own, never pyplot's global state):

* the map's rectangle, equal aspect; walls as black segments;
* known obstacles grey, unexpected ones red and hatched;
* one colour per robot: planned path dashed, actual path solid, start a circle, goal a cross;
* mode switches (each change of the controller a robot publishes on ``world/mode``, labelled with the
  new one) as markers on the robot's path; conflicts as translucent discs;
* a legend.

:func:`scenario_layers` turns a :class:`scenarios.model.ScenarioFile` (duck-typed: no import, so
``world`` does not depend on ``scenarios``) into the ``bounds``/``obstacles``/``walls``/``goals``
arguments.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np


class Obstacle(NamedTuple):
    id: str
    x: float
    y: float
    radius: float
    known: bool = True


#: ``(x_min, y_min, x_max, y_max)``
Bounds = tuple[float, float, float, float]
#: ``(x0, y0, x1, y1)``
Segment = tuple[float, float, float, float]


def _bounds(bounds: Any) -> Bounds:
    if hasattr(bounds, "x_min"):
        return float(bounds.x_min), float(bounds.y_min), float(bounds.x_max), float(bounds.y_max)
    x0, y0, x1, y1 = (float(v) for v in bounds)
    return x0, y0, x1, y1


def _obstacle(o: Any) -> Obstacle:
    if isinstance(o, Obstacle):
        return o
    if isinstance(o, Mapping):
        return Obstacle(str(o["id"]), float(o["x"]), float(o["y"]), float(o["radius"]), bool(o.get("known", True)))
    if hasattr(o, "radius"):
        return Obstacle(str(o.id), float(o.x), float(o.y), float(o.radius), bool(getattr(o, "known", True)))
    return Obstacle(*o)


def _segment(w: Any) -> Segment:
    if hasattr(w, "x0"):
        return float(w.x0), float(w.y0), float(w.x1), float(w.y1)
    x0, y0, x1, y1 = (float(v) for v in w)
    return x0, y0, x1, y1


def _points(p: Any) -> np.ndarray:
    a = np.asarray(p, dtype=float)
    return a.reshape(-1, 2) if a.size else np.zeros((0, 2))


def scenario_layers(s: Any) -> dict[str, Any]:
    """``bounds``, ``obstacles`` (known, moving at their start, unexpected), ``walls`` and ``goals`` of a scenario."""
    obstacles = [Obstacle(d.id, d.x, d.y, d.radius, True) for d in [*s.obstacles, *getattr(s, "moving", [])]]
    obstacles += [Obstacle(u.id, u.x, u.y, u.radius, False) for u in getattr(s, "unexpected", [])]
    walls = [_segment(w) for w in (s.all_walls() if hasattr(s, "all_walls") else s.walls)]
    goals = {r.name: (r.goal.x, r.goal.y) for r in s.robots if r.goal is not None}
    return {"bounds": _bounds(s.bounds), "obstacles": obstacles, "walls": walls, "goals": goals}


def render(path: str | Path, *, bounds: Any, obstacles: Iterable[Any] = (), walls: Iterable[Any] = (),
           paths_actual: Mapping[str, Any], paths_planned: Mapping[str, Any] | None = None,
           goals: Mapping[str, tuple[float, float]] | None = None,
           mode_switches: Sequence[tuple[str, float, float, str]] = (),
           conflicts: Sequence[tuple[float, float, float]] = (), title: str = "",
           width_in: float = 8.0, dpi: int = 120) -> Path:
    """Draw the picture to ``path`` (PNG) and return it; the figure's aspect is the map's."""
    from matplotlib import colormaps
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Patch, Rectangle

    path = Path(path)
    x0, y0, x1, y1 = _bounds(bounds)
    paths_planned = paths_planned or {}
    goals = goals or {}
    aspect = (y1 - y0) / (x1 - x0)
    fig = Figure(figsize=(width_in, width_in * aspect), dpi=dpi)
    FigureCanvasAgg(fig)
    # The axes fill the figure (the legend and title sit inside), so the map's aspect is the image's.
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor="black", linewidth=2))
    for s in walls:
        wx0, wy0, wx1, wy1 = _segment(s)
        ax.plot([wx0, wx1], [wy0, wy1], color="black", linewidth=2, solid_capstyle="butt", zorder=2)

    handles: list[Any] = []
    kinds = {True: False, False: False}  # which kinds of obstacle are drawn (for the legend)
    for o in map(_obstacle, obstacles):
        if o.known:
            ax.add_patch(Circle((o.x, o.y), o.radius, facecolor="0.6", edgecolor="0.3", zorder=2))
        else:
            ax.add_patch(Circle((o.x, o.y), o.radius, facecolor=(1, 0.6, 0.6), edgecolor="red",
                                hatch="///", linewidth=1.5, zorder=2))
        kinds[o.known] = True
    if kinds[True]:
        handles.append(Patch(facecolor="0.6", edgecolor="0.3", label="known obstacle"))
    if kinds[False]:
        handles.append(Patch(facecolor=(1, 0.6, 0.6), edgecolor="red", hatch="///", label="unexpected obstacle"))

    for cx, cy, cr in conflicts:
        ax.add_patch(Circle((cx, cy), cr, facecolor="orange", edgecolor="darkorange", alpha=0.3, zorder=1))
    if conflicts:
        handles.append(Patch(facecolor="orange", edgecolor="darkorange", alpha=0.3, label="conflict"))

    robots = list(dict.fromkeys([*paths_actual, *paths_planned, *goals]))
    # One colour per robot: tab10 up to ten, tab20 up to twenty, a continuous map beyond.
    if len(robots) <= 10:
        colour = {r: colormaps["tab10"](i) for i, r in enumerate(robots)}
    elif len(robots) <= 20:
        colour = {r: colormaps["tab20"](i) for i, r in enumerate(robots)}
    else:
        colour = {r: colormaps["turbo"](i / max(len(robots) - 1, 1)) for i, r in enumerate(robots)}
    # Many robots: named at their start rather than in the legend (which would cover the map).
    name_in_legend = len(robots) <= 10
    for r in robots:
        c = colour[r]
        planned = _points(paths_planned.get(r, []))
        if len(planned):
            ax.plot(planned[:, 0], planned[:, 1], linestyle="--", color=c, linewidth=1.2, alpha=0.8, zorder=3)
        actual = _points(paths_actual.get(r, []))
        if len(actual):
            ax.plot(actual[:, 0], actual[:, 1], linestyle="-", color=c, linewidth=2, zorder=4)
            ax.plot(*actual[0], marker="o", markersize=8, color=c, markeredgecolor="black", zorder=5)
        if r in goals:
            ax.plot(*goals[r], marker="x", markersize=10, markeredgewidth=2.5, color=c, zorder=5)
        if name_in_legend:
            handles.append(Line2D([], [], color=c, linewidth=2, label=r))
        elif len(actual):
            ax.text(actual[0][0], actual[0][1], f" {r}", color=c, fontsize=6, ha="left", va="bottom", zorder=7)

    for r, mx, my, label in mode_switches:
        c = colour.get(r, "black")
        ax.plot(mx, my, marker="D", markersize=6, color=c, markeredgecolor="black", zorder=6)
        if not name_in_legend:
            continue  # many robots: the labels would hide the map; the report lists the switches
        ax.annotate(label, (mx, my), xytext=(4, 4), textcoords="offset points", fontsize=7, zorder=7,
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": c, "alpha": 0.8})

    handles.append(Line2D([], [], color="0.2", linewidth=2, label="actual path"))
    if any(len(_points(p)) for p in paths_planned.values()):
        handles.append(Line2D([], [], color="0.2", linestyle="--", linewidth=1.2, label="planned path"))
    handles += [Line2D([], [], color="0.2", marker="o", linestyle="", label="start"),
                Line2D([], [], color="0.2", marker="x", linestyle="", markeredgewidth=2, label="goal")]
    if mode_switches:
        handles.append(Line2D([], [], color="0.2", marker="D", linestyle="", label="mode switch"))
    ax.legend(handles=handles, loc="best", fontsize=7, framealpha=0.7)
    if title:
        ax.text(0.01, 0.99, title, transform=ax.transAxes, ha="left", va="top", fontsize=9,
                bbox={"fc": "white", "ec": "none", "alpha": 0.8})
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png", dpi=dpi)
    return path
