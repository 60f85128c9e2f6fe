"""scenarios.picture: a run's picture is a PNG of the map's aspect, with the robots' paths drawn on it."""

from __future__ import annotations

import numpy as np
from matplotlib.image import imread

from scenarios.picture import Obstacle, render, scenario_layers

PNG = b"\x89PNG\r\n\x1a\n"


def _case(tmp_path, **extra):
    bounds = (0.0, 0.0, 20.0, 10.0)  # twice as wide as high
    actual = {"r1": np.column_stack([np.linspace(2, 18, 50), np.full(50, 2.0)]),
              "r2": np.array([[2.0, 8.0], [10.0, 5.0], [12.0, 5.0]])}
    return render(tmp_path / "sub" / "picture.png", bounds=bounds,
                  obstacles=[Obstacle("rock", 10, 5, 0.8, True), {"id": "box", "x": 15, "y": 7, "radius": 0.5,
                                                                 "known": False}],
                  walls=[(5, 9, 8, 9)], paths_actual=actual,
                  paths_planned={"r1": [(2, 2), (18, 2)], "r2": [(2, 8), (18, 8)]},
                  goals={"r1": (18, 2), "r2": (18, 8)},
                  mode_switches=[("r2", 10, 5, "avoidance")], conflicts=[(12, 5, 0.7)], title="synthetic",
                  **extra)


def test_render_writes_a_png_of_the_maps_aspect(tmp_path):
    out = _case(tmp_path)
    assert out == tmp_path / "sub" / "picture.png"
    data = out.read_bytes()
    assert data[:8] == PNG and len(data) > 0
    image = imread(out)
    height, width = image.shape[:2]
    assert abs(width / height - 2.0) < 0.02, (width, height)


def test_the_robot_path_is_drawn_over_the_background(tmp_path):
    image = imread(_case(tmp_path))[..., :3]
    height, width = image.shape[:2]
    background = image[int(0.6 * height), int(0.3 * width)]  # (6, 6) in the map: nothing drawn there
    assert np.allclose(background, 1.0)  # white

    def pixel(x, y):  # map coordinates -> pixel (row 0 is the top)
        return image[round((1 - y / 10.0) * (height - 1)), round(x / 20.0 * (width - 1))]

    # r1's actual path runs along y = 2, from x = 2 to x = 18 (clear of the legend and of the start marker).
    on_path = [pixel(x, 2.0) for x in np.linspace(4, 9, 11)]
    assert all(not np.allclose(p, background, atol=0.05) for p in on_path)
    # The known obstacle is grey, the unexpected one red-ish.
    r, g, b = pixel(10, 5.6)
    assert abs(r - g) < 0.05 and abs(g - b) < 0.05 and r < 0.8
    r, g, b = pixel(15.2, 7.0)
    assert r > g + 0.2 and r > b + 0.2


def test_render_accepts_empty_extras_and_scenario_layers(tmp_path):
    from scenarios import load

    s = load("distributed").scenario
    layers = scenario_layers(s)
    assert layers["bounds"] == (s.bounds.x_min, s.bounds.y_min, s.bounds.x_max, s.bounds.y_max)
    assert set(layers["goals"]) == {r.name for r in s.robots if r.goal is not None}
    assert len(layers["walls"]) == len(s.all_walls())
    out = render(tmp_path / "p.png", paths_actual={r.name: [(r.start.x, r.start.y)] for r in s.robots}, **layers)
    assert out.read_bytes()[:8] == PNG
