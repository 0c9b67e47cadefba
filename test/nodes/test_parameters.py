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

"""ROS parameters generated from core dataclasses: descriptors, overrides, runtime validation."""

from dataclasses import dataclass
import time

from rcl_interfaces.msg import ParameterType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from ros_sphere_robot.core.model import SphereParams
from ros_sphere_robot.core.parameters import check_fields, param
from ros_sphere_robot.core.perturbations import Perturbations
from ros_sphere_robot.nodes.diagnostics import ERROR, OK, Status, WARN
from ros_sphere_robot.nodes.parameters import DataclassParameters, ReportedParameters


def _node(ctx, overrides=()):
    return Node('param_test', context=ctx, parameter_overrides=list(overrides))


def test_descriptors_carry_unit_range_and_defaults(ros_context):
    node = _node(ros_context)
    try:
        params = DataclassParameters(node, SphereParams)
        assert params.value == SphereParams()
        desc = node.describe_parameter('shell_radius')
        assert desc.type == ParameterType.PARAMETER_DOUBLE
        assert '[m]' in desc.description
        rng = desc.floating_point_range[0]
        assert (rng.from_value, rng.to_value) == (1e-3, 10.0)
        assert node.get_parameter('shell_mass').value == 1.0
    finally:
        node.destroy_node()


def test_overrides_apply_and_bad_override_falls_back_to_default(ros_context):
    node = _node(ros_context, [Parameter('shell_mass', value=2.0),
                               Parameter('gravity', value=-3.0)])
    try:
        params = DataclassParameters(node, SphereParams)
        assert params.value.shell_mass == 2.0, 'a valid override must be applied'
        assert params.value.gravity == 9.81, 'an out-of-range override must fall back'
        assert node.get_parameter('gravity').value == 9.81
    finally:
        node.destroy_node()


def test_cross_field_violation_at_start_runs_on_defaults(ros_context):
    node = _node(ros_context, [Parameter('pendulum_com', value=0.5)])  # beyond R = 0.1 m
    try:
        params = DataclassParameters(node, SphereParams)
        assert params.value == SphereParams()
        assert node.get_parameter('pendulum_com').value == SphereParams().pendulum_com
    finally:
        node.destroy_node()


def test_runtime_change_validated_then_applied(ros_context):
    node = _node(ros_context)
    seen = []
    try:
        params = DataclassParameters(node, SphereParams, on_change=seen.append)
        ok = node.set_parameters([Parameter('shell_mass', value=3.0)])[0]
        assert ok.successful and params.value.shell_mass == 3.0 and seen[-1].shell_mass == 3.0
        bad = node.set_parameters([Parameter('shell_mass', value=-1.0)])[0]
        assert not bad.successful, 'a negative mass must be refused'
        assert params.value.shell_mass == 3.0, 'a refused change must keep the last good value'
        cross = node.set_parameters([Parameter('pendulum_com', value=0.2)])[0]
        assert not cross.successful and 'shell_radius' in cross.reason
        assert params.value.pendulum_com == SphereParams().pendulum_com
    finally:
        node.destroy_node()


def test_array_parameters_set_at_run_time_are_accepted(ros_context):
    """A double[] set through the parameter service arrives as array('d'): it must apply."""
    node = _node(ros_context)
    try:
        params = DataclassParameters(node, Perturbations)
        # As `ros2 param set` delivers it: through a rcl_interfaces Parameter message.
        msg = Parameter('disturbance.bias', value=[0.0, 0.01, 0.0]).to_parameter_msg()
        received = Parameter.from_parameter_msg(msg)
        assert type(received.value).__name__ == 'array'
        result = node.set_parameters([received])[0]
        assert result.successful, result.reason
        assert params.value.disturbance.bias == (0.0, 0.01, 0.0)
        bad = node.set_parameters([Parameter.from_parameter_msg(
            Parameter('disturbance.bias', value=[0.0, 1e9, 0.0]).to_parameter_msg())])[0]
        assert not bad.successful, 'out of range is still refused'
        assert params.value.disturbance.bias == (0.0, 0.01, 0.0), 'the last good value kept'
    finally:
        node.destroy_node()


class _Reported(ReportedParameters, Node):
    def __init__(self, ctx, overrides=(), cls=SphereParams):
        super().__init__('reported_test', context=ctx, parameter_overrides=list(overrides))
        self._init_reported_parameters()
        self.params = DataclassParameters(self, cls)
        self._done_declaring()


def set_through_service(ctx, node, params):
    """Set ``params`` as ``ros2 param set`` does (the set_parameters service); the results."""
    client_node = Node('param_client', context=ctx)
    client = AsyncParameterClient(client_node, node.get_fully_qualified_name())
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    executor.add_node(client_node)
    try:
        end = time.monotonic() + 20.0
        while not client.services_are_ready() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        future = client.set_parameters(params)
        executor.spin_until_future_complete(future, timeout_sec=20.0)
        return future.result().results
    finally:
        executor.remove_node(node)
        executor.shutdown()
        client_node.destroy_node()


def test_an_undeclared_parameter_is_refused_by_name(ros_context):
    """The reason names the parameter (rclpy's own lists none: '... parameter(s): []')."""
    node = _Reported(ros_context)
    try:
        result = set_through_service(ros_context, node, [Parameter('shell_massx', value=2.0)])[0]
        assert not result.successful
        assert "['shell_massx']" in result.reason, result.reason
        assert node.parameter_errors and 'shell_massx' in node.parameter_errors[-1]
        status = node.parameter_status(Status(OK, 'fine', {}))
        assert status.level == ERROR and 'shell_massx' in status.message
        assert node.parameter_status(Status(OK, 'fine', {})).level == OK, 'reported once'
    finally:
        node.destroy_node()


def test_every_refusal_is_one_error_line_and_one_error_status(ros_context, capfd):
    node = _Reported(ros_context)
    try:
        capfd.readouterr()
        cases = [('shell_mass', -1.0, 'shell_mass'),        # descriptor range (rclpy)
                 ('pendulum_com', 0.5, 'shell_radius')]     # cross-field (the dataclass)
        for name, value, word in cases:
            result = node.set_parameters([Parameter(name, value=value)])[0]
            assert not result.successful
            status = node.parameter_status(Status(OK, 'fine', {}))
            assert status.level == ERROR and word in status.message, status.message
            assert node.parameter_status(Status(OK, 'fine', {})).level == OK
        time.sleep(0.2)
        err = capfd.readouterr().err
        lines = [line for line in err.splitlines() if 'refused' in line]
        assert len(lines) == 2 and all('[ERROR]' in line for line in lines), err
        assert node.params.value == SphereParams(), 'the last good values stay'
    finally:
        node.destroy_node()


def test_a_parameter_on_a_fallback_keeps_the_status_at_error_until_it_is_set(ros_context):
    """
    Issue 14: a refused start value is not OK while the node runs on the default instead.

    gravity = -3 is out of range (rclpy refuses it: 9.81 instead); pendulum_com = 0.2 m lies
    outside the 0.1 m shell (SphereParams refuses the set: every field on its default), which
    also takes down the valid shell_mass = 2 kg. All three run on a value not asked for.
    """
    node = _Reported(ros_context, [Parameter('gravity', value=-3.0),
                                   Parameter('shell_mass', value=2.0),
                                   Parameter('pendulum_com', value=0.2)])
    try:
        assert node.params.value == SphereParams(), 'the node runs on the defaults'
        assert list(node.parameters_on_fallback) == ['gravity', 'shell_mass', 'pendulum_com']
        for _ in range(5):                       # not once: every diagnostic
            status = node.parameter_status(Status(OK, 'fine', {'x': 1}))
            assert status.level == ERROR, status.message
            assert ('parameter pendulum_com on fallback 0.04 (given 0.2 refused: '
                    'SphereParams.pendulum_com = 0.2 m must be below shell_radius') in (
                status.message), status.message
            assert 'parameter shell_mass on fallback 1.0 (given 2.0 refused: ' in status.message
            assert 'parameter gravity on fallback 9.81 (given -3.0 refused: ' in status.message
            assert 'out of range' in status.message, 'the reason rclpy gave'
            assert status.message.endswith('; fine'), 'the node message follows'
            assert status.values['parameters_on_fallback'] == (
                'gravity, shell_mass, pendulum_com')
            assert status.values['x'] == 1
        # A refusal at run time is reported once, on top of the fallbacks.
        assert not node.set_parameters([Parameter('pendulum_com', value=0.3)])[0].successful
        status = node.parameter_status(Status(OK, 'fine', {}))
        assert status.message.startswith('parameter change refused (pendulum_com)'), (
            status.message)
        status = node.parameter_status(Status(OK, 'fine', {}))
        assert status.level == ERROR and 'change refused' not in status.message
        assert 'pendulum_com on fallback' in status.message, 'a refused set ends nothing'
        # A valid set ends that parameter's fallback, and only that one.
        assert node.set_parameters([Parameter('pendulum_com', value=0.05)])[0].successful
        status = node.parameter_status(Status(OK, 'fine', {}))
        assert status.level == ERROR, status.message
        assert 'parameter pendulum_com on fallback' not in status.message, status.message
        assert status.values['parameters_on_fallback'] == 'gravity, shell_mass'
        results = node.set_parameters([Parameter('gravity', value=9.81),
                                       Parameter('shell_mass', value=2.0)])
        assert all(r.successful for r in results)
        status = node.parameter_status(Status(OK, 'fine', {}))
        assert (status.level, status.message) == (OK, 'fine'), 'every value as asked: OK'
        assert status.values['parameters_on_fallback'] == ''
        assert node.parameter_status(Status(WARN, 'slow', {})).level == WARN
    finally:
        node.destroy_node()


def test_only_the_refused_values_of_a_rejected_set_are_on_a_fallback(ros_context):
    """A cross-field rejection names the fields whose given value is not the one in use."""
    node = _Reported(ros_context, [Parameter('shell_radius', value=0.03),   # below l_c = 0.04
                                   Parameter('gravity', value=9.81)])       # the default anyway
    try:
        assert list(node.parameters_on_fallback) == ['shell_radius']
        status = node.parameter_status(Status(ERROR, 'broken', {}))
        assert status.level == ERROR
        assert status.message.startswith('broken; parameter shell_radius on fallback 0.1 '
                                         '(given 0.03 refused: '), 'an ERROR of its own leads'
        assert 'SphereParams rejected at start' in node.parameter_errors[-1]
        assert 'defaults (shell_radius = 0.1, not 0.03)' in node.parameter_errors[-1]
    finally:
        node.destroy_node()


@dataclass(frozen=True)
class _Loop:
    """A parameter dataclass with a read-only field (test only)."""

    rate_hz: float = param(200.0, unit='Hz', low=1.0, high=2000.0, read_only=True,
                           description='Loop rate.')
    gain: float = param(1.0, unit='', low=0.0, high=10.0, description='A gain.')

    def __post_init__(self):
        check_fields(self)


def test_a_read_only_parameter_on_a_fallback_stays_an_error(ros_context):
    node = _Reported(ros_context, [Parameter('rate_hz', value=-5.0),
                                   Parameter('gain', value='high')], cls=_Loop)
    try:
        assert node.params.value == _Loop()
        assert not node.set_parameters([Parameter('rate_hz', value=100.0)])[0].successful
        for _ in range(3):
            status = node.parameter_status(Status(OK, 'fine', {}))
            assert status.level == ERROR
            assert ('parameter rate_hz on fallback 200.0 (given -5.0 refused: '
                    in status.message), status.message
            assert 'read-only: restart with a valid value' in status.message
            assert "parameter gain on fallback 1.0 (given 'high' refused: " in status.message
            assert 'STRING' in status.message, 'a wrong type is named'
        assert node.set_parameters([Parameter('gain', value=2.0)])[0].successful
        status = node.parameter_status(Status(OK, 'fine', {}))
        assert status.level == ERROR and status.values['parameters_on_fallback'] == 'rate_hz'
    finally:
        node.destroy_node()
