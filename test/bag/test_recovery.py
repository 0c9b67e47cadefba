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
Tests of :mod:`ros_sphere_robot.bag.recovery`: abandoned bags recovered, live ones left alone.

The bag of a killed recorder is a copy of a live writer's directory taken after a flush
(:func:`bag_samples.unfinished`): what the OS holds at that point, held by nobody.
"""

import os
import shutil

from bag_samples import encoder, odom, STREAM, unfinished, write_sample
from mcap.reader import make_reader
import pytest
from ros_sphere_robot import bag as rec
from rosbags.rosbag2 import Reader


def test_open_bag_recovers_an_abandoned_bag_for_every_reader(tmp_path):
    w, killed, written = unfinished(tmp_path, n_flushed=300, n_tail=40)
    w.close()
    with pytest.raises(Exception):
        Reader(killed).open()  # what issue 12 found: rosbags cannot open it as it is
    opened = rec.open_bag(killed)
    assert opened.recovered and opened.info.complete
    assert opened.info.message_count == 301
    assert 'recovered' in opened.note and '301 messages kept' in opened.note, opened.note
    assert [(m.topic, m.log_time_ns, m.data) for m in rec.iter_messages(killed)] == \
        written[:301], 'every flushed message kept, intact and in order; the tail is lost'
    with Reader(killed) as reader:
        assert reader.message_count == 301, 'rosbags opens it after recovery'
        assert {c.topic: c.msgcount for c in reader.connections} == {
            '/robot1/contact_path': 1, '/robot1/odom': 300}
    with open(killed / 'run_0.mcap', 'rb') as f:
        assert sum(1 for _ in make_reader(f).iter_messages()) == 301, 'and so does mcap'
    again = rec.open_bag(killed)
    assert not again.recovered and again.note == '', 'a finished bag is opened as it is'


def test_a_bag_being_recorded_is_read_but_never_rewritten(tmp_path):
    w, _, written = unfinished(tmp_path, n_flushed=200, n_tail=10)
    try:
        assert rec.bag_in_use(w.path), 'the live writer holds its file'
        before = w.file.read_bytes()
        opened = rec.open_bag(w.path)
        assert not opened.recovered and opened.info.message_count == 201
        assert 'still being recorded' in opened.note, opened.note
        assert w.file.read_bytes() == before, 'a live bag is not touched'
        with pytest.raises(rec.BagError, match='being written'):
            rec.recover_bag(w.path)
        assert len(list(rec.iter_messages(w.path))) == 201, 'what is flushed is readable'
    finally:
        w.close()
    assert not rec.bag_in_use(w.path), 'close() releases it'
    assert rec.read_bag_info(w.path).message_count == len(written), 'the writer went on intact'


def test_an_unwritable_unfinished_bag_is_read_without_writing(tmp_path, monkeypatch):
    w, killed, _ = unfinished(tmp_path, n_flushed=100, n_tail=10)
    w.close()
    before = sorted((p.name, p.read_bytes()) for p in killed.iterdir())
    real_access = os.access
    # A read-only directory (tests run as root, for whom chmod does not make one).
    monkeypatch.setattr(os, 'access', lambda path, mode, **kw: (
        mode & os.W_OK == 0 and real_access(path, mode, **kw)))
    opened = rec.open_bag(killed)
    assert not opened.recovered and not opened.info.complete
    assert 'cannot be recovered' in opened.note and 'read-only' in opened.note, opened.note
    assert sorted((p.name, p.read_bytes()) for p in killed.iterdir()) == before, (
        'nothing written, no temporary file left')
    assert len(list(rec.iter_messages(killed))) == opened.info.message_count == 101
    assert not rec.open_bag(killed, recover=False).recovered


def test_a_recorder_start_recovers_only_its_own_abandoned_bags(tmp_path):
    """recover_abandoned_bags: its prefix's killed bags; never a live, finished or other bag."""
    w, killed, _ = unfinished(tmp_path, n_flushed=50, n_tail=5)
    w.close()
    bags = tmp_path / 'bags'
    shutil.copytree(killed, bags / 'robot1_2026_12_17-10_00_00')
    shutil.copytree(killed, bags / 'robot2_2026_12_17-10_00_00')       # another robot's
    finished = rec.BagWriter(bags / 'robot1_2026_12_17-11_00_00')
    finished.write(finished.add_topic('/robot1/odom', 'nav_msgs/msg/Odometry', [STREAM]),
                   encoder('nav_msgs/msg/Odometry')(odom(0)), 1)
    finished.close()
    live = rec.BagWriter(bags / 'robot1_2026_12_17-12_00_00')
    try:
        live.write(live.add_topic('/robot1/odom', 'nav_msgs/msg/Odometry', [STREAM]),
                   encoder('nav_msgs/msg/Odometry')(odom(0)), 1)
        live.flush()
        before = {p: p.read_bytes() for p in (live.file, finished.file)}
        notes = rec.recover_abandoned_bags(bags, 'robot1')
        assert len(notes) == 1 and 'robot1_2026_12_17-10_00_00' in notes[0], notes
        assert 'recovered' in notes[0] and '51 messages kept' in notes[0], notes[0]
        assert rec.read_bag_info(bags / 'robot1_2026_12_17-10_00_00').complete
        with Reader(bags / 'robot1_2026_12_17-10_00_00') as reader:
            assert reader.message_count == 51, 'rosbags opens it'
        assert not rec.read_bag_info(bags / 'robot2_2026_12_17-10_00_00').complete, (
            "another prefix's bag is that recorder's to recover")
        assert {p: p.read_bytes() for p in before} == before, 'live and finished: untouched'
        assert rec.recover_abandoned_bags(bags, 'robot1') == [], 'nothing left to recover'
        assert rec.recover_abandoned_bags(tmp_path / 'none', 'robot1') == []
    finally:
        live.close()


def test_recover_bag_leaves_a_finished_file_and_restores_its_metadata_yaml(tmp_path):
    bag = tmp_path / 'done'
    written = write_sample(bag, n_odom=20)
    before = (bag / 'done_0.mcap').read_bytes()
    (bag / 'metadata.yaml').unlink()
    info = rec.recover_bag(bag)
    assert info.complete and info.message_count == len(written)
    assert (bag / 'done_0.mcap').read_bytes() == before, 'a finished file is not rewritten'
    assert rec.read_metadata_yaml(bag)['message_count'] == len(written), (
        'a missing metadata.yaml is written from the summary')
    assert not rec.bag_in_use(bag)
