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
Perturbations of the simulated plant: dissipation, a sloped floor, disturbances, sensor noise.

Each field is a documented parameter (unit, range, description) so the ROS layer can expose it
as a plant parameter. Model mismatch is not a field here: give the plant different
:class:`~ros_sphere_robot.core.model.SphereParams` than the controller (e.g.
``SphereParams.scaled``).

How each perturbation enters the equations (``dynamics.state_derivative``)
-------------------------------------------------------------------------
The model is ``H(x) a + h(x, g) = [tau_ext, tau1, tau2]`` with ``a = [omega_dot, q_ddot]``; the
external torque on the shell ``tau_ext`` (floor axes, N m) enters the moment balance about the
contact point (rows 0:3). A pure torque (couple) does the same work ``tau_ext . omega``
whichever point it is referred to, so the energy rate is
``dE/dt = tau . q_dot + tau_ext . omega``.

* Rolling resistance ``c_r`` [N m s/rad]: ``tau_ext += -c_r (omega_x, omega_y, 0)``; removes
  energy at the rate ``c_r (omega_x^2 + omega_y^2)``.
* Spin friction ``c_s`` [N m s/rad]: ``tau_ext += -c_s (0, 0, omega_z)``; removes
  ``c_s omega_z^2``.
* Disturbance torque (floor axes) [N m]:
  ``tau_ext += bias + amplitude * sin(2 pi f t + phase)`` (f in Hz, phase in rad, the same
  frequency and phase for the three axes).
* Slope: the floor frame stays the frame of the rolling constraint and gravity is tilted in it,
  ``g_vec = g (sin(alpha) cos(beta), sin(alpha) sin(beta), -cos(alpha))`` with the slope angle
  alpha and the downhill direction beta (measured from the floor x axis towards y). A robot at
  rest accelerates along (cos beta, sin beta).
* Measurement noise (``SpherePlant.measure``): independent zero-mean Gaussian noise with the
  given standard deviations on the position, the orientation (a rotation vector with that std
  per axis composed on the left of the true quaternion), omega, q and q_dot. The process is
  seeded by the plant's ``seed``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np
from numpy.typing import NDArray

from ros_sphere_robot.core.parameters import check_fields, param

__all__ = ['DisturbanceTorque', 'MeasurementNoise', 'Perturbations', 'gravity_vector']


@dataclass(frozen=True)
class DisturbanceTorque:
    """External torque on the shell, floor axes: ``bias + amplitude sin(2 pi f t + phase)``."""

    bias: tuple[float, float, float] = param(
        (0.0, 0.0, 0.0), unit='N m', low=-100.0, high=100.0,
        description='Constant part of the external torque on the shell (floor axes x, y, z).')
    amplitude: tuple[float, float, float] = param(
        (0.0, 0.0, 0.0), unit='N m', low=-100.0, high=100.0,
        description='Amplitude of the sinusoidal part of the external torque (floor axes).')
    frequency: float = param(0.0, unit='Hz', low=0.0, high=1000.0,
                             description='Frequency f of the sinusoidal disturbance.')
    phase: float = param(0.0, unit='rad', low=-2.0 * math.pi, high=2.0 * math.pi,
                         description='Phase of the sinusoidal disturbance at t = 0.')

    def __post_init__(self) -> None:
        check_fields(self)

    def torque(self, t: float) -> NDArray[np.float64]:
        """Return the disturbance torque, shape (3,) [N m], at time ``t`` [s]."""
        s = math.sin(2.0 * math.pi * self.frequency * t + self.phase)
        return np.asarray(self.bias, dtype=float) + s * np.asarray(self.amplitude, dtype=float)


@dataclass(frozen=True)
class MeasurementNoise:
    """Standard deviations of the zero-mean Gaussian noise added by ``SpherePlant.measure``."""

    position: float = param(0.0, unit='m', low=0.0, high=10.0,
                            description='Noise std on each position coordinate.')
    orientation: float = param(0.0, unit='rad', low=0.0, high=1.0,
                               description='Noise std of each rotation-vector component '
                                           'composed with the true orientation.')
    omega: float = param(0.0, unit='rad/s', low=0.0, high=100.0,
                         description='Noise std on each shell angular-velocity component.')
    q: float = param(0.0, unit='rad', low=0.0, high=1.0,
                     description='Noise std on each gimbal angle.')
    q_dot: float = param(0.0, unit='rad/s', low=0.0, high=100.0,
                         description='Noise std on each gimbal rate.')

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def enabled(self) -> bool:
        """Whether any standard deviation is non-zero."""
        return any(v > 0.0 for v in (self.position, self.orientation, self.omega, self.q,
                                     self.q_dot))


@dataclass(frozen=True)
class Perturbations:
    """
    Plant perturbations (defaults: none). See the module docstring for the equations.

    Attributes
    ----------
    rolling_resistance : float
        Viscous rolling resistance c_r [N m s/rad], torque -c_r (omega_x, omega_y, 0).
    spin_friction : float
        Viscous spin friction c_s [N m s/rad], torque -c_s (0, 0, omega_z).
    slope : float
        Floor slope angle alpha [rad].
    slope_direction : float
        Downhill direction beta in the floor frame [rad], from x towards y.
    disturbance : DisturbanceTorque
        Time-varying external torque on the shell.
    noise : MeasurementNoise
        Measurement noise standard deviations.

    """

    rolling_resistance: float = param(
        0.0, unit='N m s/rad', low=0.0, high=100.0,
        description='Viscous rolling resistance: torque -c_r (omega_x, omega_y, 0) on the shell.')
    spin_friction: float = param(
        0.0, unit='N m s/rad', low=0.0, high=100.0,
        description='Viscous spin friction: torque -c_s omega_z about the vertical on the shell.')
    slope: float = param(0.0, unit='rad', low=0.0, high=0.5 * math.pi - 0.01,
                         description='Floor slope angle (gravity tilted in the floor frame).')
    slope_direction: float = param(
        0.0, unit='rad', low=-2.0 * math.pi, high=2.0 * math.pi,
        description='Downhill direction in the floor frame, measured from x towards y.')
    disturbance: DisturbanceTorque = field(default_factory=DisturbanceTorque)
    noise: MeasurementNoise = field(default_factory=MeasurementNoise)

    def __post_init__(self) -> None:
        check_fields(self)

    def gravity(self, g: float) -> NDArray[np.float64]:
        """Return the gravity vector (3,) [m/s^2] in the floor frame for gravity ``g``."""
        return gravity_vector(g, self.slope, self.slope_direction)

    def as_array(self) -> NDArray[np.float64]:
        """
        Pack the torque perturbations for the compiled kernels.

        Returns
        -------
        ndarray, shape (10,)
            (c_r, c_s, bias (3), amplitude (3), 2 pi f, phase).

        """
        d = self.disturbance
        return np.array([self.rolling_resistance, self.spin_friction, *d.bias, *d.amplitude,
                         2.0 * math.pi * d.frequency, d.phase], dtype=float)


def gravity_vector(g: float, slope: float = 0.0, direction: float = 0.0) -> NDArray[np.float64]:
    """
    Return gravity in the floor frame for a floor tilted by ``slope`` [rad].

    Parameters
    ----------
    g : float
        Gravitational acceleration [m/s^2].
    slope : float
        Slope angle alpha [rad].
    direction : float
        Downhill direction beta [rad] in the floor frame.

    Returns
    -------
    ndarray, shape (3,)
        ``g (sin(alpha) cos(beta), sin(alpha) sin(beta), -cos(alpha))`` [m/s^2].

    """
    sa = math.sin(slope)
    return g * np.array([sa * math.cos(direction), sa * math.sin(direction), -math.cos(slope)])
