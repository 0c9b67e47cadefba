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
Sample bags for the tests of :mod:`ros_sphere_robot.bag`: encoders, a run's topics, a killed bag.

Messages are encoded from plain dicts with ``mcap_ros2``'s CDR encoder and the schemas of the
package's own :class:`~ros_sphere_robot.bag.TypeLibrary`; the references the tests check
against come from ``rosbags``' independent Jazzy type store (:data:`STORE`). Imported by
the test modules of this directory by its (unique) name.
"""

import shutil

from mcap_ros2._dynamic import serialize_dynamic
from ros_sphere_robot import bag as rec
from rosbags.typesys import get_typestore, Stores

TYPES = rec.TypeLibrary()
STORE = get_typestore(Stores.ROS2_JAZZY)
LATCHED = rec.QosProfile(depth=1, durability='transient_local')
STREAM = rec.QosProfile(depth=100)


def encoder(type_name):
    """Return a function encoding a plain dict of ``type_name`` to CDR bytes."""
    return serialize_dynamic(type_name, TYPES.schema_text(type_name))[type_name]


def odom(i):
    """Return the plain-dict Odometry message number ``i`` of a 200 Hz stream."""
    return {'header': {'stamp': {'sec': i // 200, 'nanosec': (i % 200) * 5_000_000},
                       'frame_id': 'odom'},
            'child_frame_id': 'base_link',
            'pose': {'pose': {'position': {'x': 0.01 * i, 'y': -0.02 * i, 'z': 0.2},
                              'orientation': {'w': 1.0}}},
            'twist': {'twist': {'linear': {'x': 0.5}, 'angular': {'y': 2.5}}}}


def write_sample(bag_dir, n_odom=600, options=None):
    """Write odom at 200 Hz, joint_states, and one latched path; return what was written."""
    written = []
    enc_odom = encoder('nav_msgs/msg/Odometry')
    enc_js = encoder('sensor_msgs/msg/JointState')
    enc_path = encoder('nav_msgs/msg/Path')
    t0 = 1_700_000_000_000_000_000
    with rec.BagWriter(bag_dir, options) as w:
        c_path = w.add_topic('/robot1/contact_path', 'nav_msgs/msg/Path', [LATCHED])
        c_odom = w.add_topic('/robot1/odom', 'nav_msgs/Odometry', [STREAM])
        c_js = w.add_topic('/robot1/joint_states', 'sensor_msgs/msg/JointState', [STREAM])
        path = {'header': {'frame_id': 'odom'}, 'poses': [
            {'header': {'frame_id': 'odom'}, 'pose': {'position': {'x': float(k)}}}
            for k in range(5)]}
        data = enc_path(path)
        w.write(c_path, data, t0, t0 - 1000)
        written.append(('/robot1/contact_path', t0, data))
        for i in range(n_odom):
            t = t0 + 1_000_000 + i * 5_000_000
            data = enc_odom(odom(i))
            w.write(c_odom, data, t)
            written.append(('/robot1/odom', t, data))
            if i % 2 == 0:
                js = {'header': {'stamp': {'sec': i // 200}}, 'name': ['pendulum_q1',
                                                                       'pendulum_q2'],
                      'position': [0.1 * i, -0.1 * i], 'velocity': [1.0, 2.0],
                      'effort': [0.3, -0.4]}
                data = enc_js(js)
                w.write(c_js, data, t + 10)
                written.append(('/robot1/joint_states', t + 10, data))
    return written


def unfinished(tmp_path, n_flushed=300, n_tail=40):
    """
    Return (live writer, copy of its bag as SIGKILL leaves it, messages written).

    ``n_flushed`` odom messages and one latched path are flushed, ``n_tail`` more written but
    not; the copy (a directory of the same name elsewhere) is what the OS holds at that point,
    and nobody holds it, like the bag of a killed recorder.
    """
    enc, enc_path = encoder('nav_msgs/msg/Odometry'), encoder('nav_msgs/msg/Path')
    w = rec.BagWriter(tmp_path / 'live' / 'run', rec.BagWriterOptions(compression='none'))
    c_path = w.add_topic('/robot1/contact_path', 'nav_msgs/msg/Path', [LATCHED])
    c_odom = w.add_topic('/robot1/odom', 'nav_msgs/msg/Odometry', [STREAM])
    written = [('/robot1/contact_path', 0, enc_path({'header': {'frame_id': 'odom'}}))]
    w.write(c_path, written[0][2], 0)
    for i in range(n_flushed + n_tail):
        if i == n_flushed:
            w.flush()
        written.append(('/robot1/odom', 1_000 + i * 5_000_000, enc(odom(i))))
        w.write(c_odom, written[-1][2], written[-1][1])
    killed = tmp_path / 'killed' / 'run'
    shutil.copytree(w.path, killed)
    return w, killed, written
