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

"""Path and pose messages <-> arrays: faithful round trips, headers, bad values passed through."""

import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from ros_sphere_robot.adapters.paths import (ns_to_stamp, path_to_poses, pose_stamped_to_poses,
                                             poses_to_path, poses_to_pose_stamped,
                                             seconds_to_duration, stamp_to_ns, StampedPoses,
                                             xy_to_path)
from ros_sphere_robot.core.errors import InvalidInputError


def _random_poses(n, seed=3):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return StampedPoses(frame_id='odom', stamp_ns=12_345_678_901,
                        positions=rng.normal(size=(n, 3)), quaternions=q)


def test_stamp_round_trip_is_exact():
    for ns in (0, 1, 999_999_999, 1_000_000_000, 1_765_612_345_123_456_789):
        assert stamp_to_ns(ns_to_stamp(ns)) == ns, f'stamp {ns} ns must survive the round trip'
    assert stamp_to_ns(ns_to_stamp(-5)) == 0, 'a negative time is clamped to 0 (Time is unsigned)'


def test_path_round_trip_through_cdr_is_exact():
    poses = _random_poses(7)
    msg = deserialize_message(serialize_message(poses_to_path(poses)), Path)
    back = path_to_poses(msg)
    assert back.frame_id == 'odom' and back.stamp_ns == poses.stamp_ns
    np.testing.assert_array_equal(back.positions, poses.positions)
    np.testing.assert_array_equal(back.quaternions, poses.quaternions)
    assert all(p.header.frame_id == 'odom' for p in msg.poses), 'poses carry the path header'


def test_empty_path_gives_zero_poses_not_an_error():
    back = path_to_poses(Path())
    assert len(back) == 0 and back.positions.shape == (0, 3) and back.quaternions.shape == (0, 4)


def test_bad_values_pass_through_unchanged_for_the_core_to_judge():
    msg = xy_to_path([[0.0, 0.0], [math.nan, 1.0], [math.inf, 1e12]], 'map', 5)
    back = path_to_poses(msg)
    assert math.isnan(back.xy[1, 0]) and math.isinf(back.xy[2, 0]) and back.xy[2, 1] == 1e12
    assert back.frame_id == 'map', 'the frame is reported as received'


def test_pose_stamped_round_trip():
    poses = _random_poses(1, seed=8)
    msg = poses_to_pose_stamped(poses)
    assert isinstance(msg, PoseStamped)
    back = pose_stamped_to_poses(msg)
    np.testing.assert_array_equal(back.positions, poses.positions)
    np.testing.assert_array_equal(back.quaternions, poses.quaternions)
    assert back.stamp_ns == poses.stamp_ns and back.frame_id == 'odom'


def test_xy_to_path_puts_points_at_height_with_identity_orientation():
    msg = xy_to_path([[1.0, 2.0], [3.0, 4.0]], 'odom', 0, z=0.1)
    back = path_to_poses(msg)
    np.testing.assert_array_equal(back.positions, [[1.0, 2.0, 0.1], [3.0, 4.0, 0.1]])
    np.testing.assert_array_equal(back.quaternions, [[0, 0, 0, 1.0]] * 2)


@pytest.mark.parametrize('seconds, sec, nanosec', [
    (0.0, 0, 0), (0.1, 0, 100_000_000), (2.5, 2, 500_000_000), (0.9999999999, 1, 0)])
def test_seconds_to_duration_rounds_to_the_nanosecond_and_carries_into_seconds(seconds, sec,
                                                                               nanosec):
    d = seconds_to_duration(seconds)
    assert (d.sec, d.nanosec) == (sec, nanosec)


@pytest.mark.parametrize('seconds', [-1e-3, math.inf, math.nan])
def test_seconds_to_duration_refuses_negative_and_non_finite_durations(seconds):
    with pytest.raises(InvalidInputError, match='a duration must be finite and >= 0 s'):
        seconds_to_duration(seconds)
