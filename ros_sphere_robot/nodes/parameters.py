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
ROS parameter layer generated from the core's parameter dataclasses.

:class:`DataclassParameters` declares every leaf field of a parameter dataclass (see
:mod:`ros_sphere_robot.core.parameters`) as a ROS parameter with a ``ParameterDescriptor``
(description with unit, numeric range, read-only for structural fields), reads YAML overrides,
and validates runtime changes by building a candidate dataclass: a change the dataclass rejects
is refused with its reason, and the last good value is kept.

Out-of-range or mistyped values at start are not fatal: the node logs one clear error naming
the parameter and runs on the documented default.

:class:`ReportedParameters` (a ``Node`` mixin) makes every refusal, at start or at run time,
whatever refused it (rclpy's descriptor ranges, the dataclass's cross-field checks, an
undeclared name), one ERROR log line and an ERROR on the node's next diagnostics
(:meth:`ReportedParameters.parameter_status`).
"""

from __future__ import annotations

import array
import typing
from typing import Any, Callable, Generic, TypeVar

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType, SetParametersResult)
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterNotDeclaredException)
from rclpy.node import Node
from rclpy.parameter import Parameter

from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.parameters import from_flat, iter_specs, ParamSpec, to_flat
from ros_sphere_robot.nodes.common import ERROR, Status

T = TypeVar('T')

_FLOAT_MAX = 1.7976931348623157e308


def _ros_type(tp: Any) -> int:
    if tp is bool:
        return ParameterType.PARAMETER_BOOL
    if tp is int:
        return ParameterType.PARAMETER_INTEGER
    if tp is float:
        return ParameterType.PARAMETER_DOUBLE
    if tp is str:
        return ParameterType.PARAMETER_STRING
    if typing.get_origin(tp) is tuple:
        args = typing.get_args(tp)
        if args and args[0] is str:
            return ParameterType.PARAMETER_STRING_ARRAY
        return ParameterType.PARAMETER_DOUBLE_ARRAY
    raise TypeError(f'unsupported parameter type {tp!r}')


def descriptor_for(name: str, tp: Any, spec: ParamSpec) -> ParameterDescriptor:
    """Build the ``ParameterDescriptor`` of one field from its :class:`ParamSpec`."""
    unit = f' [{spec.unit}]' if spec.unit not in ('', '-') else ''
    desc = ParameterDescriptor(name=name, type=_ros_type(tp),
                               description=spec.description + unit,
                               read_only=spec.read_only)
    constraints = []
    if tp is float and (spec.low is not None or spec.high is not None):
        desc.floating_point_range = [FloatingPointRange(
            from_value=float(spec.low if spec.low is not None else -_FLOAT_MAX),
            to_value=float(spec.high if spec.high is not None else _FLOAT_MAX), step=0.0)]
    elif tp is int and (spec.low is not None or spec.high is not None):
        desc.integer_range = [IntegerRange(
            from_value=int(spec.low if spec.low is not None else -2**63),
            to_value=int(spec.high if spec.high is not None else 2**63 - 1), step=1)]
    elif spec.low is not None or spec.high is not None:
        constraints.append(f'each element in [{spec.low}, {spec.high}]')
    if spec.choices:
        constraints.append('one of: ' + ', '.join(spec.choices))
    if spec.read_only:
        constraints.append('read-only: set at start (YAML or --ros-args -p)')
    desc.additional_constraints = '; '.join(constraints)
    return desc


def _to_ros_value(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _from_ros_value(value: Any) -> Any:
    """
    Return a parameter value as the dataclasses hold it: arrays as tuples.

    A ``double[]`` set at run time arrives as ``array('d', ...)`` (from a YAML file at start:
    a list); the dataclass fields are tuples.
    """
    if isinstance(value, (list, tuple, array.array)):
        return tuple(value)
    return value


class DataclassParameters(Generic[T]):
    """
    ROS parameters of one node, declared from a parameter dataclass.

    Parameters
    ----------
    node : rclpy.node.Node
        The node that owns the parameters.
    cls : type
        The parameter dataclass (frozen, validated in ``__post_init__``).
    prefix : str
        Optional namespace for the names (``'robot.'``).
    on_change : callable, optional
        Called with the new validated instance after an accepted runtime change.

    Attributes
    ----------
    value : T
        The current, validated parameter object (the last good one).

    """

    def __init__(self, node: Node, cls: type[T], prefix: str = '',
                 on_change: Callable[[T], None] | None = None) -> None:
        self._node = node
        self._cls = cls
        self._prefix = prefix
        self._on_change = on_change
        self._names: list[str] = []
        values: dict[str, Any] = {}
        for name, tp, default, spec in iter_specs(cls):
            full = prefix + name
            desc = descriptor_for(full, tp, spec)
            try:
                p = node.declare_parameter(full, _to_ros_value(default), desc)
            except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
                node.get_logger().error(
                    f'parameter {full}: {exc}; using the default {default!r}')
                p = node.declare_parameter(full, _to_ros_value(default), desc,
                                           ignore_override=True)
            self._names.append(full)
            values[name] = _from_ros_value(p.value)
        try:
            self.value: T = from_flat(cls, values)
        except ParameterError as exc:
            node.get_logger().error(f'parameters of {cls.__name__} rejected at start: {exc}; '
                                    'running on the documented defaults')
            self.value = cls()
            for name, v in to_flat(self.value).items():
                node.set_parameters([Parameter(prefix + name, value=_to_ros_value(v))])
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._on_post_set)

    def _candidate(self, params: list[Parameter]) -> T | None:
        flat = to_flat(self.value)
        touched = False
        for p in params:
            if p.name.startswith(self._prefix) and p.name in self._names:
                flat[p.name[len(self._prefix):]] = _from_ros_value(p.value)
                touched = True
        return from_flat(self._cls, flat) if touched else None

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        try:
            self._candidate(params)
        except ParameterError as exc:
            if not isinstance(self._node, ReportedParameters):  # it logs every refusal
                self._node.get_logger().error(f'parameter change refused: {exc}')
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _on_post_set(self, params: list[Parameter]) -> None:
        candidate = self._candidate(params)
        if candidate is None:
            return
        self.value = candidate
        if self._on_change is not None:
            self._on_change(candidate)


class ReportedParameters:
    """
    Mixin for a ``Node``: remember every parameter refused at start or at run time.

    Out-of-range and mistyped values are refused by rclpy's descriptors (at declaration and on
    ``set_parameters``) before any callback sees them; this mixin records each refusal so the
    node's diagnostics can report it (the log line comes from
    :class:`~ros_sphere_robot.nodes.parameters.DataclassParameters` at start, from here at run
    time).
    """

    parameter_errors: list[str]

    def _init_reported_parameters(self) -> None:
        self.__dict__.setdefault('parameter_errors', [])
        self._declaring = True

    def _done_declaring(self) -> None:
        self._declaring = False
        self._n_errors_reported = len(self.parameter_errors)

    def _new_parameter_error(self) -> str:
        """Return the latest refusal not reported yet ('' if none), for the diagnostics."""
        if len(self.parameter_errors) <= getattr(self, '_n_errors_reported', 0):
            return ''
        self._n_errors_reported = len(self.parameter_errors)
        return self.parameter_errors[-1]

    def declare_parameter(self, name: str, value: Any = None, descriptor: Any = None,
                          ignore_override: bool = False) -> Parameter:
        """Declare as ``Node.declare_parameter``; record a refused override."""
        try:
            return super().declare_parameter(  # type: ignore[misc]
                name, value, descriptor, ignore_override)
        except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
            # Node.__init__ declares use_sim_time before _init_reported_parameters runs.
            self.__dict__.setdefault('parameter_errors', []).append(
                f'parameter {name} at start: {exc}')
            raise

    def _record(self, params: list[Parameter], result: SetParametersResult) -> None:
        if getattr(self, '_declaring', False):
            # DataclassParameters sets fields only after a cross-field rejection at start
            # (which it has logged): it is resetting them to the defaults.
            text = 'parameters rejected at start; running on the documented defaults'
            if text not in self.parameter_errors:
                self.parameter_errors.append(text)
            return
        if not result.successful:
            names = ', '.join(p.name for p in params)
            text = f'parameter change refused ({names}): {result.reason}'
            self.parameter_errors.append(text)
            self.get_logger().error(text)  # type: ignore[attr-defined]

    def _check_declared(self, parameter_list: list[Parameter]) -> None:
        """
        Raise ``ParameterNotDeclaredException`` naming the undeclared parameters (recorded).

        rclpy's own check consumes its generator of names in ``any()`` and reports an empty
        list ("Invalid access to undeclared parameter(s): []"); ``ros2 param set`` shows the
        exception's text as the reason.
        """
        if getattr(self, '_allow_undeclared_parameters', False):
            return
        names = [p.name for p in parameter_list
                 if not self.has_parameter(p.name)]  # type: ignore[attr-defined]
        if names:
            exc = ParameterNotDeclaredException(names)
            self._record(parameter_list, SetParametersResult(
                successful=False, reason=f'{exc} (ros2 param list shows the declared ones)'))
            raise exc

    def set_parameters(self, parameter_list: list[Parameter]) -> list[SetParametersResult]:
        """Set as ``Node.set_parameters``; record refusals."""
        self._check_declared(parameter_list)
        results = super().set_parameters(parameter_list)  # type: ignore[misc]
        for p, r in zip(parameter_list, results):
            self._record([p], r)
        return results

    def set_parameters_atomically(self, parameter_list: list[Parameter]) -> SetParametersResult:
        """Set as ``Node.set_parameters_atomically`` (the parameter service); record refusals."""
        self._check_declared(parameter_list)
        result = super().set_parameters_atomically(parameter_list)  # type: ignore[misc]
        self._record(parameter_list, result)
        return result

    def parameter_status(self, status: Status) -> Status:
        """
        Return ``status`` with the parameter refusal not reported yet, as an ERROR.

        The refusal's text leads the message (after an ERROR the node had anyway, it
        follows it); ``parameter_errors`` (the count) is added to the values either way.
        """
        values = {**status.values, 'parameter_errors': len(self.parameter_errors)}
        error = self._new_parameter_error()
        if not error:
            return Status(status.level, status.message, values)
        message = f'{status.message}; {error}' if status.level >= ERROR else error
        return Status(ERROR, message, values)
