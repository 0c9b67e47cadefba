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

Invalid values at start are not fatal; the node runs on a *fallback* instead. An
out-of-range or mistyped value is replaced by its documented default; a set of values the
dataclass rejects as a whole (a cross-field check: ``robot.pendulum_com`` above
``robot.shell_radius``) puts every field of that dataclass on its default. Either way one
ERROR log line names the parameters and the reason.

:class:`ReportedParameters` (a ``Node`` mixin) reports what the node runs on in its
diagnostics (:meth:`ReportedParameters.parameter_status`):

* a parameter on a fallback since start (its given value was refused, or differs from the
  default put in its place by a cross-field rejection) keeps the node's diagnostic at ERROR,
  every publication, with a message naming the parameter, its fallback, the given value and
  the reason (``parameter robot.pendulum_com on fallback 0.04 (given 0.2 refused: ...)``) and
  the value ``parameters_on_fallback`` (the names, comma-separated). A successful set of that
  parameter at run time ends its fallback; a read-only one stays on it until a restart with a
  valid value.
* a change refused at run time (rclpy's descriptor ranges, the dataclass's cross-field
  checks, an undeclared name) keeps the last good value, which is valid: one ERROR log line
  and an ERROR on the node's next diagnostic only.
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
from ros_sphere_robot.nodes.diagnostics import ERROR, Status

T = TypeVar('T')

_FLOAT_MAX = 1.7976931348623157e308
_FALLBACKS_SHOWN = 3   # in a diagnostic message; the values list them all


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


def _show(value: Any) -> str:
    """Format a parameter value for a message (floats with 6 significant digits)."""
    if isinstance(value, float):
        text = f'{value:.6g}'
        return text if any(c in text for c in '.en') else text + '.0'   # -3.0, not -3
    if isinstance(value, (tuple, list, array.array)):
        return '[' + ', '.join(_show(v) for v in value) + ']'
    return repr(value)


def _start_refusal_reason(exc: Exception, name: str) -> str:
    """
    Return the reason of rclpy's refusal of an override at declaration, without its wrapping.

    rclpy words it ``Invalid parameter value (-3.0) for parameter. Reason: Parameter g out of
    range Min: 0.0, Max: 100.0, value: -3.0: g`` (a type: ``Trying to set parameter 'g' to
    's' of type 'STRING', expecting type 'DOUBLE': g``).
    """
    text = str(exc)
    if text.endswith(f': {name}'):
        text = text[:-len(name) - 2]
    return text.split('Reason: ', 1)[-1]


def _given_override(node: Node, name: str) -> Any:
    """Return the start override of ``name`` (``None`` if rclpy does not say)."""
    override = getattr(node, '_parameter_overrides', {}).get(name)
    return None if override is None else _from_ros_value(override.value)


class Fallback(typing.NamedTuple):
    """
    A parameter that runs on its default because the value it was given at start was refused.

    Attributes
    ----------
    name : str
        Full parameter name (``robot.pendulum_com``).
    value : Any
        The default in use.
    given : Any
        The refused value (``None`` when unknown).
    reason : str
        Why it was refused.
    read_only : bool
        Not settable at run time: only a restart with a valid value ends the fallback.

    """

    name: str
    value: Any
    given: Any
    reason: str
    read_only: bool

    def text(self) -> str:
        """Return the clause of a diagnostic message that states this fallback."""
        given = '' if self.given is None else f'given {_show(self.given)} '
        hint = '; read-only: restart with a valid value' if self.read_only else ''
        return (f'parameter {self.name} on fallback {_show(self.value)} '
                f'({given}refused: {self.reason}{hint})')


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
        read_only: dict[str, bool] = {}
        fallbacks: list[Fallback] = []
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
                fallbacks.append(Fallback(full, default, _given_override(node, full),
                                          _start_refusal_reason(exc, full), spec.read_only))
            self._names.append(full)
            values[name] = _from_ros_value(p.value)
            read_only[name] = spec.read_only
        rejection = ''
        try:
            self.value: T = from_flat(cls, values)
        except ParameterError as exc:
            self.value = cls()
            defaults = to_flat(self.value)
            # The fields whose given value is not the default now in use: the one the check
            # names and any other override that went down with it.
            replaced = [Fallback(prefix + name, v, values[name], str(exc), read_only[name])
                        for name, v in defaults.items() if values[name] != v]
            rejection = (f'parameters of {cls.__name__} rejected at start: {exc}; running on '
                         'the documented defaults (' + '; '.join(
                             f'{f.name} = {_show(f.value)}, not {_show(f.given)}'
                             for f in replaced) + ')')
            node.get_logger().error(rejection)
            for name, v in defaults.items():
                node.set_parameters([Parameter(prefix + name, value=_to_ros_value(v))])
            fallbacks += replaced
        if isinstance(node, ReportedParameters):
            node._note_fallbacks(fallbacks, rejection)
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
    Mixin for a ``Node``: report parameters on a fallback and every refused parameter change.

    Out-of-range and mistyped values are refused by rclpy's descriptors (at declaration and on
    ``set_parameters``) before any callback sees them; this mixin records each refusal, and
    :class:`~ros_sphere_robot.nodes.parameters.DataclassParameters` tells it which parameters
    run on a fallback since start, so the node's diagnostics can report both
    (:meth:`parameter_status`). The log line comes from ``DataclassParameters`` at start, from
    here at run time.

    Attributes
    ----------
    parameter_errors : list of str
        Every refusal so far, at start and at run time (its length is the diagnostic value
        ``parameter_errors``).

    """

    parameter_errors: list[str]

    def _init_reported_parameters(self) -> None:
        self.__dict__.setdefault('parameter_errors', [])
        self.__dict__.setdefault('_fallbacks', {})
        self._declaring = True

    def _done_declaring(self) -> None:
        self._declaring = False
        self._n_errors_reported = len(self.parameter_errors)

    @property
    def parameters_on_fallback(self) -> dict[str, Fallback]:
        """Return the parameters on a fallback since start, by name (a copy)."""
        return dict(self.__dict__.get('_fallbacks', {}))

    def _note_fallbacks(self, fallbacks: list[Fallback], rejection: str) -> None:
        """Record parameters put on a fallback at start (``rejection``: a cross-field one)."""
        recorded = self.__dict__.setdefault('_fallbacks', {})
        for fallback in fallbacks:
            recorded[fallback.name] = fallback
        if rejection:
            self.parameter_errors.append(rejection)

    def _end_fallbacks(self, params: list[Parameter]) -> None:
        """End the fallback of each parameter in ``params`` (just set successfully)."""
        recorded = self.__dict__.get('_fallbacks', {})
        for p in params:
            if recorded.pop(p.name, None) is not None:
                self.get_logger().info(  # type: ignore[attr-defined]
                    f'parameter {p.name} set to {_show(_from_ros_value(p.value))}: '
                    'no longer on a fallback')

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
            # (which it has logged and notes as fallbacks): it is resetting them to the
            # defaults.
            return
        if result.successful:
            self._end_fallbacks(params)
        else:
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
        Return ``status`` with the parameters on a fallback and the newest refusal, as ERROR.

        A refusal at run time not reported yet makes this one call ERROR; while any parameter
        is on a fallback (since start), every call returns ERROR naming it (at most three in
        the message; ``parameters_on_fallback`` lists all). Their text leads the message (the
        refusal first), the node's own message follows (or leads, when it is an ERROR
        itself). The values
        ``parameter_errors`` (the count of refusals) and ``parameters_on_fallback`` (the
        names, comma-separated) are added either way.
        """
        fallbacks = list(self.__dict__.get('_fallbacks', {}).values())
        values = {**status.values, 'parameter_errors': len(self.parameter_errors),
                  'parameters_on_fallback': ', '.join(f.name for f in fallbacks)}
        error = self._new_parameter_error()
        parts = [error] if error else []
        parts += [f.text() for f in fallbacks[:_FALLBACKS_SHOWN]]
        if len(fallbacks) > _FALLBACKS_SHOWN:
            parts.append(f'{len(fallbacks) - _FALLBACKS_SHOWN} more parameter(s) on fallback '
                         '(parameters_on_fallback)')
        if not parts:
            return Status(status.level, status.message, values)
        if status.message:
            parts.insert(0 if status.level >= ERROR else len(parts), status.message)
        return Status(ERROR, '; '.join(parts), values)
