# Copyright 2026 ros_sphere_robot maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Goal-path validation, simplification and the contact path (core/paths.py)."""

import math

import numpy as np
import pytest

from ros_sphere_robot.core.errors import InvalidInputError, ParameterError, PathError
from ros_sphere_robot.core.paths import (contact_path, path_length, PathLimits,
                                         polyline_from_segments, polyline_segments,
                                         prepare_path, simplify_path, validate_goal_position,
                                         validate_path)


@pytest.mark.parametrize('points, words', [
    (np.zeros((0, 2)), 'empty'),
    ([], 'empty'),
    ([[1.0, 2.0]], 'single pose'),
    ([[0.0, 0.0], [np.nan, 1.0]], 'not finite'),
    ([[0.0, 0.0], [1.0, np.inf]], 'not finite'),
    ([[0.0, 0.0], [1e9, 0.0]], 'max_coordinate_m'),
    ([[0.0, 0.0, 0.0], [1.0, 0.0, -1e12]], 'max_coordinate_m'),
    (np.zeros((3, 4)), 'shape'),
    (np.zeros(5), 'shape'),
    ([[1.0, 1.0], [1.0, 1.0], [1.0, 1.0 + 1e-7]], 'coincide'),
    ([['a', 'b'], ['c', 'd']], 'numeric'),
])
def test_bad_paths_raise_one_clear_path_error(points, words):
    with pytest.raises(PathError, match=words) as info:
        validate_path(points, PathLimits())
    assert isinstance(info.value, InvalidInputError) and isinstance(info.value, ValueError), \
        'PathError must be catchable as InvalidInputError / ValueError'


def test_too_many_poses_is_named():
    pts = np.column_stack([np.arange(11.0), np.zeros(11)])
    with pytest.raises(PathError, match='11 poses, more than max_poses = 10'):
        validate_path(pts, PathLimits(max_poses=10))


def test_limits_are_checked():
    with pytest.raises(ParameterError, match='max_poses'):
        PathLimits(max_poses=1)
    with pytest.raises(ParameterError, match='simplify_tolerance_m'):
        PathLimits(simplify_tolerance_m=-1.0)


def test_duplicates_removed_and_counted():
    pts = [[0, 0, 0], [0, 0, 0], [1, 0, 0], [1, 0, 0], [1 + 1e-6, 0, 0], [1, 1, 0]]
    out, info = validate_path(pts, PathLimits())
    np.testing.assert_allclose(out, [[0, 0], [1, 0], [1, 1]])
    assert info.n_input == 6 and info.n_duplicates == 3 and info.n_output == 3
    assert '3 duplicate' in info.summary()


def test_simplification_recovers_corners_of_dense_polyline():
    corners = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.5], [-1.0, 3.0], [-1.0, 3.5]])
    dense = [corners[:1]]
    for a, b in zip(corners[:-1], corners[1:]):
        s = np.linspace(0.0, 1.0, 120)[1:, None]
        dense.append(a + s * (b - a))
    dense = np.vstack(dense)
    assert len(dense) > 450
    out = simplify_path(dense, 1e-3)
    np.testing.assert_allclose(out, corners, atol=1e-12,
                               err_msg='RDP must keep exactly the corners of a dense polyline')


def test_simplification_respects_tolerance_on_a_curve():
    s = np.linspace(0.0, math.pi, 500)
    arc = np.column_stack([np.cos(s), np.sin(s)])
    tol = 0.01
    out = simplify_path(arc, tol)
    assert 5 < len(out) < 40, f'an arc within 1 cm of its chords needs ~10-20 stops: {len(out)}'
    # every dropped point lies within tol of the simplified polyline
    dmin = np.full(len(arc), np.inf)
    for a, b in zip(out[:-1], out[1:]):
        ab = b - a
        t = np.clip((arc - a) @ ab / (ab @ ab), 0, 1)
        dmin = np.minimum(dmin, np.linalg.norm(arc - a - t[:, None] * ab, axis=1))
    assert dmin.max() <= tol + 1e-12


def test_doubling_back_keeps_turning_point():
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 0.0]])
    np.testing.assert_allclose(simplify_path(pts, 0.1), pts,
                               err_msg='a reversal point is 1 m off the chord segment')


def test_contact_path_starts_at_robot():
    goal = np.array([[0.004, 0.0], [0.5, 0.0], [0.5, 0.5]])
    verts, n = contact_path([0.0, 0.0], goal, PathLimits(start_tolerance_m=0.01))
    np.testing.assert_allclose(verts, [[0, 0], [0.5, 0], [0.5, 0.5]])
    assert n == 1
    verts, n = contact_path([1.0, 1.0], goal, PathLimits())
    np.testing.assert_allclose(verts[0], [1.0, 1.0])
    assert n == 0 and len(verts) == 4


def test_contact_path_at_goal_is_single_vertex():
    verts, n = contact_path([0.0, 0.0], [[0.001, 0.0], [0.0, 0.002]], PathLimits())
    assert verts.shape == (1, 2) and n == 2


def test_prepare_path_pipeline():
    s = np.linspace(0.0, 1.0, 500)
    pts = np.column_stack([s, np.zeros_like(s), np.zeros_like(s)])
    pts = np.vstack([pts, [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]])
    prep = prepare_path([0.0, 0.0], pts, PathLimits())
    np.testing.assert_allclose(prep.vertices, [[0, 0], [1, 0], [1, 1]], atol=1e-12)
    assert prep.info.n_duplicates == 1
    assert prep.info.n_input == 502 and prep.info.n_output == 3
    assert prep.info.summary()


def test_prepare_path_rejects_bad_start():
    with pytest.raises(PathError, match='start'):
        prepare_path([np.nan, 0.0], [[0, 0], [1, 0]])


def test_segments_round_trip():
    rng = np.random.default_rng(3)
    a = rng.uniform(-math.pi, math.pi, 6)
    L = rng.uniform(0.1, 2.0, 6)
    verts = polyline_from_segments([0.3, -0.2], a, L)
    a2, L2 = polyline_segments(verts)
    np.testing.assert_allclose(L2, L, rtol=1e-12)
    np.testing.assert_allclose(np.angle(np.exp(1j * (a2 - a))), 0.0, atol=1e-12)
    assert path_length(verts) == pytest.approx(L.sum(), rel=1e-12)


def test_goal_positions_are_checked_like_path_poses():
    limits = PathLimits(max_coordinate_m=10.0)
    np.testing.assert_array_equal(validate_goal_position([1.0, 2.0, 0.3], limits), [1.0, 2.0])
    for bad, words in (([np.nan, 0.0], 'not finite'), ([0.0, 11.0], 'max_coordinate_m'),
                       ([1.0], 'coordinates')):
        with pytest.raises(PathError, match=words):
            validate_goal_position(bad, limits)
