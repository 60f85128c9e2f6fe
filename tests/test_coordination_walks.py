"""Where a person pacing to and fro will be: straight on until the end ahead is known, then between the ends."""

from __future__ import annotations

import numpy as np
import pytest

from coordination.walks import ends, free_ahead, positions, possible_walks


def trail(a, b, step=0.1):
    (ax, ay), (bx, by) = a, b
    n = int(round(np.hypot(bx - ax, by - ay) / step)) + 1
    return np.stack([np.linspace(ax, bx, n), np.linspace(ay, by, n)], axis=1)


def test_on_the_first_walk_the_person_is_taken_to_walk_straight_on():
    seen = trail((0.0, 0.0), (2.0, 0.0))  # walked from x = 0 to 2, now at 2 walking on east
    when = np.array([0.0, 1.0, 5.0])
    (x, y), = positions(2.0, 0.0, 0.6, 0.0, seen, when)
    assert np.allclose(x, [2.0, 2.6, 5.0]) and np.allclose(y, 0.0)


def test_coming_back_the_person_turns_at_each_end_seen():
    """Paced x = 0 .. 4 along y = 1, now at x = 3 walking west at 0.5 m/s: at x = 0 in 6 s, back at x = 2 in 10 s,
    at x = 4 in 14 s, and at x = 3 again in 16 s, a whole loop later."""
    seen = np.vstack([trail((0.0, 1.0), (4.0, 1.0)), trail((4.0, 1.0), (3.0, 1.0))])
    assert np.allclose(ends(3.0, 1.0, -1.0, 0.0, seen), (-1.0, 3.0))
    when = np.array([0.0, 2.0, 6.0, 10.0, 14.0, 16.0])
    straight, to_and_fro = positions(3.0, 1.0, -0.5, 0.0, seen, when)
    assert np.allclose(straight[0], [3.0, 2.0, 0.0, -2.0, -4.0, -5.0])
    assert np.allclose(to_and_fro[0], [3.0, 2.0, 0.0, 2.0, 4.0, 3.0]) and np.allclose(to_and_fro[1], 1.0)


def test_points_off_the_line_of_the_walk_do_not_make_an_end():
    """Someone who walked north along x = 5 and now walks east along y = 0 from (5, 0): the north walk is no end."""
    seen = np.vstack([trail((5.0, 3.0), (5.0, 0.0)), trail((5.0, 0.0), (5.5, 0.0))])
    assert ends(5.5, 0.0, 1.0, 0.0, seen) == (-0.5, 0.0)
    assert len(positions(5.5, 0.0, 1.0, 0.0, seen, np.array([1.0]))) == 1


def test_someone_standing_stays_where_they_are():
    (x, y), = positions(1.0, 2.0, 0.0, 0.0, trail((0.0, 2.0), (1.0, 2.0)), np.array([0.0, 3.0]))
    assert np.allclose(x, 1.0) and np.allclose(y, 2.0)


def test_walking_straight_on_is_a_guess_for_as_long_as_asked():
    (x, y), = positions(2.0, 0.0, 0.6, 0.0, np.zeros((0, 2)), np.array([1.0, 4.0, 5.0]), straight_for=4.0)
    assert x[:2].tolist() == pytest.approx([2.6, 4.4]) and np.isnan(x[2]) and np.isnan(y[2])
    (x, _), = positions(2.0, 0.0, 0.0, 0.0, np.zeros((0, 2)), np.array([9.0]), straight_for=4.0)
    assert x.tolist() == [2.0]  # standing: where they stand, however long


def test_free_ahead_stops_at_the_first_wall_or_the_bounds_less_the_radius():
    walls = np.array([[5.0, 0.0, 5.0, 4.0], [8.0, 0.0, 8.0, 10.0]])
    assert free_ahead(1.0, 2.0, 1.0, 0.0, walls, (0, 0, 10, 10), radius=0.3) == pytest.approx(3.7)
    assert free_ahead(1.0, 6.0, 1.0, 0.0, walls, (0, 0, 10, 10)) == pytest.approx(7.0)  # over the first wall
    assert free_ahead(1.0, 6.0, 0.0, -1.0, walls, (0, 0, 10, 10)) == pytest.approx(6.0)  # the bounds
    u = np.sqrt(0.5)
    assert free_ahead(1.0, 1.0, u, u, np.zeros((0, 4)), (0, 0, 10, 10)) == pytest.approx(9.0 / u)


def test_before_the_end_ahead_is_known_every_place_they_may_turn_at_is_a_walk_of_its_own():
    """Walked x = 0 .. 1 along y = 0 at 0.5 m/s, a wall 3 m ahead: turning at 1.5, 2, 2.5 or 3 m (every 0.5 m,
    and where the wall makes them), each walk guessed until they would be back at x = 0."""
    seen = trail((0.0, 0.0), (1.0, 0.0))
    when = np.arange(0.0, 20.0, 0.5)
    walks = possible_walks(1.0, 0.0, 0.5, 0.0, seen, when, farthest=2.0, spacing=0.5)
    assert len(walks) == 4
    for turn, (x, y) in zip([1.5, 2.0, 2.5, 3.0], walks):
        guessed = when <= (2 * (turn - 1.0) + 1.0) / 0.5
        assert np.all(np.isnan(x[~guessed])) and np.allclose(y[guessed], 0.0)
        assert np.nanmax(x) == pytest.approx(turn) and np.nanmin(x) == pytest.approx(0.0)
        k = int(round((turn - 1.0) / 0.5 / 0.5))  # when they get to the turn
        assert x[k] == pytest.approx(turn)
    # Once they have turned, the walk is known: one, for ever.
    back = np.vstack([seen, trail((1.0, 0.0), (2.0, 0.0)), trail((2.0, 0.0), (1.5, 0.0))])
    (x, y), = possible_walks(1.5, 0.0, -0.5, 0.0, back, when, farthest=1.5)
    assert not np.isnan(x).any() and x.min() == pytest.approx(0.0) and x.max() == pytest.approx(2.0)


def test_someone_standing_is_where_they_stand():
    (x, y), = possible_walks(1.0, 2.0, 0.0, 0.0, np.zeros((0, 2)), np.arange(5.0), farthest=3.0)
    assert np.allclose(x, 1.0) and np.allclose(y, 2.0)
