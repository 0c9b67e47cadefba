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
One source of truth for parameters: dataclass fields that carry their unit, range and text.

Parameters are typed frozen dataclasses whose fields carry their unit, range and description.

A parameter dataclass declares each field with :func:`param`::

    @dataclass(frozen=True)
    class ControllerRates:
        rate_hz: float = param(200.0, unit='Hz', low=1.0, high=2000.0,
                               description='Control loop rate.', read_only=True)

        def __post_init__(self) -> None:
            check_fields(self)

:func:`check_fields` validates every field (type, finiteness, range, tuple length) and raises
:class:`~ros_sphere_robot.core.errors.ParameterError` naming the field. Nested parameter
dataclasses are allowed as fields (they validate themselves). The ROS layer
(``ros_sphere_robot.nodes.parameters``) generates ``ParameterDescriptor`` s from the same
metadata, so the default, unit, range and description live in exactly one place.

Supported field types: ``float``, ``int``, ``bool``, ``str``, ``tuple[float, ...]`` (a fixed
length is taken from the default), and nested parameter dataclasses.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import math
import typing
from typing import Any, Iterator

from ros_sphere_robot.core.errors import ParameterError

__all__ = ['ParamSpec', 'param', 'check_fields', 'iter_specs', 'field_type', 'from_flat',
           'to_flat']


@dataclass(frozen=True)
class ParamSpec:
    """
    Metadata of one parameter field.

    Attributes
    ----------
    unit : str
        SI unit (``''`` for dimensionless, ``'-'`` for counts and flags).
    description : str
        One sentence for users; shown in ``ros2 param describe``.
    low, high : float or None
        Inclusive bounds (each element of a tuple must satisfy them). ``None``: unbounded.
    read_only : bool
        Structural parameters (rates, topic layout, model size) that cannot change at runtime.
    choices : tuple of str, optional
        Allowed values of a string parameter.

    """

    unit: str
    description: str
    low: float | None = None
    high: float | None = None
    read_only: bool = False
    choices: tuple[str, ...] | None = None


def param(default: Any, *, unit: str, description: str, low: float | None = None,
          high: float | None = None, read_only: bool = False,
          choices: tuple[str, ...] | None = None) -> Any:
    """
    Declare a parameter field with its default, unit, range and description.

    Parameters
    ----------
    default : float, int, bool, str or tuple of float
        Default value (tuples are immutable, so they are safe defaults).
    unit, description, low, high, read_only, choices
        See :class:`ParamSpec`.

    Returns
    -------
    dataclasses.Field
        To be assigned to a dataclass attribute.

    """
    spec = ParamSpec(unit=unit, description=description, low=low, high=high,
                     read_only=read_only, choices=choices)
    return dataclasses.field(default=default, metadata={'spec': spec})


def field_type(cls: type, name: str) -> Any:
    """Return the resolved type annotation of field ``name`` of dataclass ``cls``."""
    return typing.get_type_hints(cls)[name]


def _check_number(owner: str, name: str, value: Any, spec: ParamSpec, kind: type) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f'{owner}.{name} must be a {kind.__name__}, got {value!r}')
    if kind is int and not isinstance(value, int):
        raise ParameterError(f'{owner}.{name} must be an integer, got {value!r}')
    if not math.isfinite(value):
        raise ParameterError(f'{owner}.{name} must be finite, got {value!r}')
    unit = f' {spec.unit}' if spec.unit not in ('', '-') else ''
    if spec.low is not None and value < spec.low:
        raise ParameterError(f'{owner}.{name} = {value!r}{unit} is below its minimum '
                             f'{spec.low!r}{unit}')
    if spec.high is not None and value > spec.high:
        raise ParameterError(f'{owner}.{name} = {value!r}{unit} is above its maximum '
                             f'{spec.high!r}{unit}')


def check_fields(obj: Any) -> None:
    """
    Validate every :func:`param` field of a parameter dataclass instance.

    Parameters
    ----------
    obj : dataclass instance
        Typically ``self`` in ``__post_init__``.

    Raises
    ------
    ParameterError
        With a message naming the class, the field, the value and the violated bound.

    """
    owner = type(obj).__name__
    hints = typing.get_type_hints(type(obj))
    for f in dataclasses.fields(obj):
        spec = f.metadata.get('spec')
        value = getattr(obj, f.name)
        if spec is None:
            continue
        tp = hints[f.name]
        origin = typing.get_origin(tp)
        if tp is float:
            _check_number(owner, f.name, value, spec, float)
        elif tp is int:
            _check_number(owner, f.name, value, spec, int)
        elif tp is bool:
            if not isinstance(value, bool):
                raise ParameterError(f'{owner}.{f.name} must be a bool, got {value!r}')
        elif tp is str:
            if not isinstance(value, str):
                raise ParameterError(f'{owner}.{f.name} must be a string, got {value!r}')
            if spec.choices is not None and value not in spec.choices:
                raise ParameterError(f'{owner}.{f.name} = {value!r} is not one of '
                                     f'{", ".join(spec.choices)}')
        elif origin is tuple:
            if not isinstance(value, tuple):
                raise ParameterError(f'{owner}.{f.name} must be a tuple, got {value!r}')
            default = f.default
            if isinstance(default, tuple) and len(default) and len(value) != len(default):
                raise ParameterError(f'{owner}.{f.name} must have {len(default)} elements, '
                                     f'got {len(value)}')
            for i, v in enumerate(value):
                _check_number(owner, f'{f.name}[{i}]', v, spec, float)


def iter_specs(cls: type, prefix: str = '') -> Iterator[tuple[str, Any, Any, ParamSpec]]:
    """
    Yield ``(dotted_name, type, default, spec)`` for every leaf parameter of ``cls``.

    Nested parameter dataclasses are flattened with dotted names (``perturbation.slope_rad``).
    """
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            yield from iter_specs(tp, prefix + f.name + '.')
            continue
        spec = f.metadata.get('spec')
        if spec is None:
            continue
        yield prefix + f.name, tp, f.default, spec


def to_flat(obj: Any, prefix: str = '') -> dict[str, Any]:
    """Flatten a parameter dataclass instance to ``{dotted_name: value}``."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out.update(to_flat(value, prefix + f.name + '.'))
        elif f.metadata.get('spec') is not None:
            out[prefix + f.name] = value
    return out


def from_flat(cls: type, values: dict[str, Any], prefix: str = '') -> Any:
    """
    Build a parameter dataclass from ``{dotted_name: value}`` (missing keys keep defaults).

    Values are coerced to the field type where that is lossless (int -> float, list -> tuple).

    Raises
    ------
    ParameterError
        When a value has the wrong type or is out of range.

    """
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        key = prefix + f.name
        if dataclasses.is_dataclass(tp):
            kwargs[f.name] = from_flat(tp, values, key + '.')
            continue
        if key not in values or f.metadata.get('spec') is None:
            continue
        v = values[key]
        if tp is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        elif typing.get_origin(tp) is tuple and isinstance(v, (list, tuple)):
            v = tuple(float(x) if isinstance(x, int) and not isinstance(x, bool) else x
                      for x in v)
        kwargs[f.name] = v
    try:
        return cls(**kwargs)
    except ParameterError:
        raise
    except (TypeError, ValueError) as exc:
        raise ParameterError(f'{cls.__name__}: {exc}') from exc
