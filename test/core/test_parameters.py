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

"""core.parameters: param() metadata, check_fields, iter_specs, from_flat / to_flat."""

import dataclasses
from dataclasses import dataclass
import math
import re

import pytest

from ros_sphere_robot.core.errors import ParameterError
from ros_sphere_robot.core.parameters import (check_fields, field_type, from_flat, iter_specs,
                                              param, ParamSpec, to_flat)


@dataclass(frozen=True)
class Inner:
    """A nested group (``inner.``)."""

    gain: float = param(2.0, unit='N m/rad', low=0.0, high=10.0, description='A gain.')
    axis: tuple[float, float, float] = param((0.0, 0.0, 1.0), unit='', low=-1.0, high=1.0,
                                             description='A unit axis.')

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True)
class Outer:
    """A parameter dataclass with every supported field type."""

    rate_hz: float = param(200.0, unit='Hz', low=1.0, high=2000.0, read_only=True,
                           description='Loop rate.')
    count: int = param(3, unit='-', low=0, high=20, description='A count.')
    enabled: bool = param(True, unit='-', description='A flag.')
    mode: str = param('fast', unit='-', choices=('fast', 'exact'), description='A mode.')
    frame_id: str = param('odom', unit='-', description='A free string.')
    offset_m: float = param(0.0, unit='m', description='Unbounded.')
    inner: Inner = Inner()
    not_a_param: int = 7

    def __post_init__(self) -> None:
        check_fields(self)


# -- param(), iter_specs, field_type --------------------------------------------------------
def test_param_keeps_the_default_and_its_spec_in_the_field_metadata():
    f = {f.name: f for f in dataclasses.fields(Outer)}['rate_hz']
    assert f.default == 200.0
    assert f.metadata['spec'] == ParamSpec(unit='Hz', description='Loop rate.', low=1.0,
                                           high=2000.0, read_only=True, choices=None)
    assert Outer().rate_hz == 200.0


def test_iter_specs_flattens_nested_groups_with_dotted_names_and_skips_plain_fields():
    specs = {name: (tp, default, spec) for name, tp, default, spec in iter_specs(Outer)}
    assert list(specs) == ['rate_hz', 'count', 'enabled', 'mode', 'frame_id', 'offset_m',
                           'inner.gain', 'inner.axis']
    assert specs['inner.gain'][:2] == (float, 2.0) and specs['inner.gain'][2].unit == 'N m/rad'
    assert specs['mode'][2].choices == ('fast', 'exact')
    prefixed = [name for name, *_ in iter_specs(Inner, 'robot.')]
    assert prefixed == ['robot.gain', 'robot.axis']


def test_field_type_resolves_the_annotations():
    assert field_type(Outer, 'count') is int
    assert field_type(Outer, 'inner') is Inner
    assert field_type(Inner, 'axis') == tuple[float, float, float]


# -- check_fields: refusals with clear messages ---------------------------------------------
@pytest.mark.parametrize('kwargs, message', [
    ({'rate_hz': 0.5}, 'Outer.rate_hz = 0.5 Hz is below its minimum 1.0 Hz'),
    ({'rate_hz': 5000.0}, 'Outer.rate_hz = 5000.0 Hz is above its maximum 2000.0 Hz'),
    ({'count': 21}, 'Outer.count = 21 is above its maximum 20'),
    ({'count': 2.0}, 'Outer.count must be an integer, got 2.0'),
    ({'count': True}, 'Outer.count must be a'),   # a bool is no int (message: "a int")
    ({'rate_hz': 'fast'}, "Outer.rate_hz must be a float, got 'fast'"),
    ({'rate_hz': math.nan}, 'Outer.rate_hz must be finite, got nan'),
    ({'offset_m': math.inf}, 'Outer.offset_m must be finite, got inf'),
    ({'enabled': 1}, 'Outer.enabled must be a bool, got 1'),
    ({'mode': 'slow'}, "Outer.mode = 'slow' is not one of fast, exact"),
    ({'frame_id': 3}, 'Outer.frame_id must be a string, got 3'),
])
def test_check_fields_refuses_a_bad_value_naming_class_field_value_and_bound(kwargs, message):
    with pytest.raises(ParameterError) as info:
        Outer(**kwargs)
    assert str(info.value).startswith(message)
    assert str(info.value) == message or 'got True' in str(info.value)
    assert isinstance(info.value, ValueError), 'a ParameterError is a ValueError too'


@pytest.mark.parametrize('axis, message', [
    ((0.0, 1.0), 'Inner.axis must have 3 elements, got 2'),
    ((0.0, 2.0, 0.0), 'Inner.axis[1] = 2.0 is above its maximum 1.0'),
    ([0.0, 0.0, 1.0], 'Inner.axis must be a tuple, got [0.0, 0.0, 1.0]'),
    ((0.0, math.nan, 1.0), 'Inner.axis[1] must be finite, got nan'),
])
def test_check_fields_checks_tuples_element_by_element(axis, message):
    with pytest.raises(ParameterError, match='^' + re.escape(message) + '$'):
        Inner(axis=axis)


def test_check_fields_accepts_the_bounds_themselves_and_unbounded_values():
    o = Outer(rate_hz=1.0, count=20, offset_m=-1e12, mode='exact')
    assert (o.rate_hz, o.count, o.offset_m, o.mode) == (1.0, 20, -1e12, 'exact')
    assert Outer(rate_hz=2000).rate_hz == 2000, 'an int is a valid float value'
    assert Outer(not_a_param=-99).not_a_param == -99, 'a field without param() is not checked'


# -- to_flat / from_flat --------------------------------------------------------------------
def test_to_flat_and_from_flat_round_trip_the_defaults_and_changed_values():
    flat = to_flat(Outer())
    assert flat == {'rate_hz': 200.0, 'count': 3, 'enabled': True, 'mode': 'fast',
                    'frame_id': 'odom', 'offset_m': 0.0, 'inner.gain': 2.0,
                    'inner.axis': (0.0, 0.0, 1.0)}
    assert from_flat(Outer, flat) == Outer()
    changed = Outer(count=5, mode='exact', inner=Inner(gain=0.5, axis=(1.0, 0.0, 0.0)))
    assert from_flat(Outer, to_flat(changed)) == changed
    assert to_flat(Inner(), 'robot.') == {'robot.gain': 2.0, 'robot.axis': (0.0, 0.0, 1.0)}
    assert from_flat(Inner, to_flat(Inner(gain=1.0), 'robot.'), 'robot.') == Inner(gain=1.0)


def test_from_flat_keeps_defaults_for_missing_keys_and_ignores_unknown_ones():
    o = from_flat(Outer, {'count': 4, 'inner.gain': 3.0, 'nonsense': 1, 'not_a_param': 8})
    assert o == Outer(count=4, inner=Inner(gain=3.0))
    assert o.not_a_param == 7, 'a field without param() is no parameter'


def test_from_flat_coerces_losslessly_ints_to_floats_and_lists_to_tuples():
    o = from_flat(Outer, {'rate_hz': 100, 'inner.axis': [0, 1, 0]})
    assert o.rate_hz == 100.0 and type(o.rate_hz) is float
    assert o.inner.axis == (0.0, 1.0, 0.0) and all(type(v) is float for v in o.inner.axis)
    assert from_flat(Outer, {'count': 7}).count == 7 and type(from_flat(Outer, {
        'count': 7}).count) is int, 'an int field stays int'


def test_from_flat_refuses_wrong_types_and_values_out_of_range():
    with pytest.raises(ParameterError, match=r'^Outer\.count must be an integer, got 2\.5$'):
        from_flat(Outer, {'count': 2.5})
    with pytest.raises(ParameterError, match=r'^Inner\.gain = 11\.0 N m/rad is above its '
                                             r'maximum 10\.0 N m/rad$'):
        from_flat(Outer, {'inner.gain': 11.0})
    with pytest.raises(ParameterError, match=r"^Outer\.mode = 'slow' is not one of fast, "
                                             r'exact$'):
        from_flat(Outer, {'mode': 'slow'})
    with pytest.raises(ParameterError, match=r'^Outer\.enabled must be a bool'):
        from_flat(Outer, {'enabled': 'yes'})


def test_from_flat_turns_other_construction_errors_into_parameter_errors():
    """A dataclass's own check raising ValueError is reported as a ParameterError."""

    @dataclass(frozen=True)
    class Ordered:
        low: float = param(0.0, unit='m', description='Lower end.')
        high: float = param(1.0, unit='m', description='Upper end.')

        def __post_init__(self) -> None:
            check_fields(self)
            if self.low > self.high:
                raise ValueError('low must not exceed high')

    with pytest.raises(ParameterError, match=r'^Ordered: low must not exceed high$'):
        from_flat(Ordered, {'low': 2.0})
    assert from_flat(Ordered, {'low': 0.5}) == Ordered(low=0.5)
