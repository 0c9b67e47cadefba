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

"""
Benchmark of the raw-CDR fast path (adapters.wire) against the rclpy message-object path.

Run: ``python bench/bench_wire.py`` (``--help`` for options). Prints the median time per call
[us] of each step of the 200 Hz message exchange, the fast path next to the rclpy-object path
it replaces: the plant's encoding of odom and joint_states (``OdometryEncoder.encode`` vs
``SphereState.from_array`` + ``odometry_from_state`` + ``serialize_message``), the
controller's decoding of both into the state (``decode_*`` + ``state_array`` vs
``deserialize_message`` + ``state_from_messages``), and the effort command both ways. Each
figure is the median over repeats of the mean of a batch of calls (wall clock, one thread).
Not a pass/fail test; the figures are for the machine it runs on.
"""

import argparse
import os
import time

from nav_msgs.msg import Odometry
import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from ros_sphere_robot.adapters.paths import ns_to_stamp
from ros_sphere_robot.adapters.state import (effort_from_msg, EFFORT_LABEL, effort_to_msg,
                                             JOINT_NAMES, joint_state_from_state,
                                             odometry_from_state, pose_covariance,
                                             state_from_messages, twist_covariance)
from ros_sphere_robot.adapters.wire import (decode_effort, decode_joint_state,
                                            decode_odometry, encode_effort, JointStateEncoder,
                                            OdometryEncoder, state_array)
from ros_sphere_robot.core.kinematics import quat_from_rotvec
from ros_sphere_robot.core.model import SphereState
from ros_sphere_robot.core.perturbations import MeasurementNoise
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

RADIUS = 0.1
STAMP_NS = 1_234_567_890_123


def _median_us(fn, batch, repeats):
    """Return the median over ``repeats`` of the mean time of ``batch`` calls of fn [us]."""
    for _ in range(min(batch, 100)):
        fn()
    clock = time.perf_counter
    means = []
    for _ in range(repeats):
        t0 = clock()
        for _ in range(batch):
            fn()
        means.append((clock() - t0) / batch)
    return float(np.median(means)) * 1e6


def _cases(noise):
    """Return {step: (fast path, rclpy-object path)} for one realistic state."""
    state = SphereState(position=[0.3, -0.2], quaternion=quat_from_rotvec([0.3, -1.1, 0.7]),
                        omega=[0.5, 2.0, -0.4], q=[0.2, -0.3], q_dot=[1.0, 2.0])
    x = state.to_array()
    tau = np.array([0.1, -0.2])
    stamp = ns_to_stamp(STAMP_NS)
    odom_enc = OdometryEncoder(RADIUS, 'odom', 'base_link', pose_covariance(noise))
    joints_enc = JointStateEncoder(JOINT_NAMES)
    odom_cdr = odom_enc.encode(x, STAMP_NS)
    joints_cdr = joints_enc.encode(x[9:11], x[11:13], tau, STAMP_NS)
    effort_cdr = encode_effort(tau, EFFORT_LABEL)

    def encode_odom_fast():
        cov = twist_covariance(noise, x[2:6], RADIUS) if noise is not None else None
        return odom_enc.encode(x, STAMP_NS, cov)

    def encode_odom_rclpy():
        return serialize_message(odometry_from_state(SphereState.from_array(x), stamp, RADIUS,
                                                     noise=noise))

    def decode_state_fast():
        return state_array(decode_odometry(odom_cdr), decode_joint_state(joints_cdr),
                           JOINT_NAMES)

    def decode_state_rclpy():
        return state_from_messages(deserialize_message(odom_cdr, Odometry),
                                   deserialize_message(joints_cdr, JointState)).to_array()

    odom_fields, joint_fields = decode_odometry(odom_cdr), decode_joint_state(joints_cdr)
    odom_msg = deserialize_message(odom_cdr, Odometry)
    joints_msg = deserialize_message(joints_cdr, JointState)
    return {
        'encode odom': (encode_odom_fast, encode_odom_rclpy),
        'encode joint_states': (
            lambda: joints_enc.encode(x[9:11], x[11:13], tau, STAMP_NS),
            lambda: serialize_message(joint_state_from_state(SphereState.from_array(x), tau,
                                                             stamp))),
        'decode odom': (lambda: decode_odometry(odom_cdr),
                        lambda: deserialize_message(odom_cdr, Odometry)),
        'decode joint_states': (lambda: decode_joint_state(joints_cdr),
                                lambda: deserialize_message(joints_cdr, JointState)),
        'state from decoded messages': (
            lambda: state_array(odom_fields, joint_fields, JOINT_NAMES),
            lambda: state_from_messages(odom_msg, joints_msg).to_array()),
        'odom + joint_states -> state': (decode_state_fast, decode_state_rclpy),
        'encode effort_cmd': (lambda: encode_effort(tau, EFFORT_LABEL),
                              lambda: serialize_message(effort_to_msg(tau))),
        'decode effort_cmd': (lambda: decode_effort(effort_cdr),
                              lambda: effort_from_msg(deserialize_message(effort_cdr,
                                                                          Float64MultiArray))),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--batch', type=int, default=2000, help='calls per timed batch')
    parser.add_argument('--repeats', type=int, default=15, help='timed batches per figure')
    parser.add_argument('--noise', action='store_true',
                        help='with measurement noise (covariances computed per message)')
    args = parser.parse_args(argv)
    noise = MeasurementNoise(position=0.01, orientation=0.02, omega=0.3) if args.noise else None
    print(f'machine: {os.cpu_count()} cores; median us per call (mean of {args.batch} calls, '
          f'median of {args.repeats}); noise {"on" if noise else "off"}')
    print(f'  {"step":30s} {"wire":>8s} {"rclpy":>8s} {"ratio":>7s}')
    for step, (fast, slow) in _cases(noise).items():
        t_fast = _median_us(fast, args.batch, args.repeats)
        t_slow = _median_us(slow, args.batch, args.repeats)
        print(f'  {step:30s} {t_fast:8.2f} {t_slow:8.2f} {t_slow / t_fast:6.1f}x')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
