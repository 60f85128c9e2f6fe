"""Where a person pacing to and fro will be: straight on until the end ahead is known, then between the ends."""

from __future__ import annotations

import numpy as np
import pytest

from coordination.walks import ends, positions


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
