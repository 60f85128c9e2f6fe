"""The roadmap: free vertices and edges, a grid line through a door, terminals as vertices."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from control.geometry import ObstacleSet, segment_clearance, signed_distance
from coordination.roadmap import build_roadmap

DOOR_WALLS = np.array([[5.0, 0.0, 5.0, 4.4], [5.0, 5.6, 5.0, 10.0]])  # a 1.2 m door in a wall at x = 5


def components(road):
    n = road.n_vertices
    g = csr_matrix((np.ones(len(road.indices)), road.indices, road.indptr), shape=(n, n))
    return connected_components(g, directed=False)[0]


def packed(discs, walls):
    m = len(walls)
    return ObstacleSet(np.asarray(discs, float).reshape(-1, 3), walls[:, :2], walls[:, 2:], np.arange(m),
                       np.zeros(m, bool))


def test_a_grid_line_goes_through_a_door_and_every_edge_keeps_the_clearance():
    terminals = np.array([[1.0, 1.0], [9.0, 9.0], [5.0, 5.0]])
    road, vid = build_roadmap((0, 0, 10, 10), np.zeros((0, 3)), DOOR_WALLS, 0.2, terminals=terminals)
    assert components(road) == 1
    np.testing.assert_allclose(road.xy[vid], terminals)
    e = road.edges
    obs = packed(np.zeros((0, 3)), DOOR_WALLS)
    assert segment_clearance(road.xy[e[:, 0]], road.xy[e[:, 1]], obs).min() >= 0.25 - 1e-9
    assert signed_distance(road.xy, obs).min() >= 0.25 - 1e-9
    grid = road.xy[: road.n_grid]
    d = np.hypot(*(grid[:, None] - grid[None]).transpose(2, 0, 1))
    assert d[~np.eye(len(grid), dtype=bool)].min() >= road.separation


def test_equal_terminals_share_a_vertex_and_discs_are_avoided():
    discs = np.array([[5.0, 5.0, 1.0]])
    terminals = np.array([[1.0, 1.0], [1.0, 1.0 + 1e-9], [8.5, 8.2]])
    road, vid = build_roadmap((0, 0, 10, 10), discs, np.zeros((0, 4)), 0.2, terminals=terminals)
    assert vid[0] == vid[1] != vid[2]
    assert np.hypot(*(road.xy - discs[0, :2]).T).min() >= 1.25 - 1e-9


@pytest.mark.parametrize("point", [(5.0, 5.2), (0.1, 3.0), (5.0, 2.0)])
def test_a_terminal_in_an_obstacle_is_named(point):
    terminals = np.array([[1.0, 1.0], point])
    with pytest.raises(ValueError, match=r"terminal 1 at \("):
        build_roadmap((0, 0, 10, 10), [[5.0, 5.0, 1.0]], DOOR_WALLS, 0.2, terminals=terminals)


def test_an_isolated_terminal_is_named():
    box = np.array([[7, 7, 9, 7], [9, 7, 9, 9], [9, 9, 7, 9], [7, 9, 7, 7]], float)  # a closed room
    with pytest.raises(ValueError, match=r"terminal 1 at \(8.000, 8.000\) cannot be linked"):
        build_roadmap((0, 0, 10, 10), np.zeros((0, 3)), box, 0.2, terminals=np.array([[1.0, 1.0], [8.0, 8.0]]))
