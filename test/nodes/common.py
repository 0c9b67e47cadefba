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

"""Stand-ins shared by the node-mixin tests (a mixin run on a small host, no ROS)."""


class RecordingLogger:
    """A node logger stand-in that keeps ``(level, text)`` lines."""

    def __init__(self):
        self.lines = []

    def info(self, text, **_kwargs):
        self.lines.append(('info', text))

    def warning(self, text, **_kwargs):
        self.lines.append(('warning', text))

    def error(self, text, **_kwargs):
        self.lines.append(('error', text))

    def count(self, level, words):
        """Return how many ``level`` lines contain ``words``."""
        return sum(1 for lv, text in self.lines if lv == level and words in text)
