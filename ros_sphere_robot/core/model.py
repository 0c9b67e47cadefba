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
Value objects of the pendulum-driven spherical robot: physical parameters and state.

Conventions (REP 103, SI units; see ``shared/reference/THESIS_NOTES.md`` Sec. 2)
------------------------------------------------------------------------------
* Floor frame (the thesis's Sigma_b): x, y on the floor, z up. The shell centre is at height R.
  A sloped floor is modelled by tilting gravity in this frame (``perturbations``), so the
  floor frame stays the frame of the rolling constraint.
* Shell: thin spherical shell, mass ``m``, radius ``R``, central inertia (2/3) m R^2 I.
  Orientation: unit quaternion, scalar-last (x, y, z, w) like ROS and scipy's ``Rotation``,
  rotating shell-frame vectors into the floor frame. Angular velocity ``omega`` in floor axes.
  Rolling without slipping: v_centre = omega x (R e_z), i.e. (vx, vy) = R (omega_y, -omega_x).
* Pendulum: hung at the shell centre by a 2-DOF gimbal, relative orientation R_y(q1) R_x(q2)
  in the shell frame; axes e1 = (0, 1, 0), e2 = (cos q1, 0, -sin q1) (shell frame). Its body
  axis points straight down at q = 0 with the shell frame aligned with the floor frame. Mass
  ``m_p``, COM at distance ``l_c`` from the centre, central inertia diag(J_t, J_t, J_a).
  The gimbal is singular at q2 = +-pi/2. Motor torques tau1 e1 + tau2 e2 [N m] act on the
  pendulum, their negative on the shell.

State array layout (13 floats), documented once here and used by every module
-----------------------------------------------------------------------------
===== ================= ======================================
index  name              meaning [unit]
===== ================= ======================================
0:2    position          shell centre (x, y) in the floor frame [m]
2:6    quaternion        shell orientation (x, y, z, w) [-]
6:9    omega             shell angular velocity, floor axes [rad/s]
9:11   q                 gimbal angles (q1, q2) [rad]
11:13  q_dot             gimbal rates [rad/s]
===== ================= ======================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ros_sphere_robot.core.errors import InvalidInputError, ParameterError
from ros_sphere_robot.core.kinematics import gimbal_from_direction, quats_to_matrices
from ros_sphere_robot.core.parameters import check_fields, param

__all__ = ['SphereParams', 'HoopParams', 'SphereState', 'STATE_SIZE', 'POS', 'QUAT', 'OMEGA',
           'Q', 'QDOT']

STATE_SIZE = 13
POS = slice(0, 2)
QUAT = slice(2, 6)
OMEGA = slice(6, 9)
Q = slice(9, 11)
QDOT = slice(11, 13)

_BEAM_LENGTH = 0.08  # m; our example robot (THESIS_NOTES Sec. 2), not the thesis's values


@dataclass(frozen=True)
class HoopParams:
    """
    Reduced hoop-pendulum parameters (thesis eqs. (2.22)-(2.27)), exact in straight rolling.

    Attributes
    ----------
    J_o : float
        Shell central inertia (2/3) m R^2 [kg m^2].
    J_c : float
        Shell inertia about the contact point plus the total mass at the centre,
        J_o + (m + m_p) R^2 [kg m^2].
    J_p : float
        Pendulum inertia about the pivot, J_t + m_p l_c^2 [kg m^2].
    m_p : float
        Pendulum mass [kg].
    l : float
        Pendulum COM distance from the centre [m].
    R : float
        Shell radius [m].
    g : float
        Gravity [m/s^2].

    """

    J_o: float
    J_c: float
    J_p: float
    m_p: float
    l: float
    R: float
    g: float


@dataclass(frozen=True)
class SphereParams:
    """
    Physical parameters of the ball-pendulum robot (defaults: our example robot).

    The thesis's physical values are unknown (THESIS_NOTES Sec. 8); the defaults are the
    example robot of our notes: R = 0.1 m, m = 1 kg, m_p = 1.5 kg, a uniform beam of length
    0.08 m pivoted at the centre (l_c = 0.04 m, J_t = m_p (2 l)^2 / 12, J_a = 0).

    Validation: every field within its documented range (positive masses and radius,
    non-negative inertias), l_c < R, and J_a <= 2 J_t (principal inertias of a rigid body);
    :class:`~ros_sphere_robot.core.errors.ParameterError` otherwise.
    """

    shell_mass: float = param(1.0, unit='kg', low=1e-3, high=1e3,
                              description='Mass m of the thin spherical shell.')
    shell_radius: float = param(0.1, unit='m', low=1e-3, high=10.0,
                                description='Radius R of the shell.')
    pendulum_mass: float = param(1.5, unit='kg', low=1e-3, high=1e3,
                                 description='Mass m_p of the pendulum.')
    pendulum_com: float = param(0.04, unit='m', low=1e-4, high=10.0,
                                description='Distance l_c of the pendulum COM from the centre '
                                            '(must be below the shell radius).')
    pendulum_inertia_transverse: float = param(
        1.5 * _BEAM_LENGTH ** 2 / 12.0, unit='kg m^2', low=0.0, high=1e3,
        description='Central inertia J_t of the pendulum about its transverse axes.')
    pendulum_inertia_axial: float = param(0.0, unit='kg m^2', low=0.0, high=1e3,
                                          description='Central inertia J_a of the pendulum '
                                                      'about its body axis.')
    gravity: float = param(9.81, unit='m/s^2', low=0.0, high=100.0,
                           description='Gravitational acceleration g.')

    def __post_init__(self) -> None:
        check_fields(self)
        if self.pendulum_com >= self.shell_radius:
            raise ParameterError(f'SphereParams.pendulum_com = {self.pendulum_com} m must be '
                                 f'below shell_radius = {self.shell_radius} m')
        # triangle inequality of the principal inertias of a rigid body: J_a <= J_t + J_t
        if self.pendulum_inertia_axial > 2.0 * self.pendulum_inertia_transverse * (1 + 1e-12):
            raise ParameterError(
                f'SphereParams.pendulum_inertia_axial = {self.pendulum_inertia_axial} kg m^2 '
                f'exceeds 2 * pendulum_inertia_transverse = '
                f'{2.0 * self.pendulum_inertia_transverse} kg m^2 (no rigid body has it)')

    @classmethod
    def uniform_beam(cls, shell_mass: float = 1.0, shell_radius: float = 0.1,
                     pendulum_mass: float = 1.5, beam_length: float = _BEAM_LENGTH,
                     gravity: float = 9.81) -> SphereParams:
        """
        Thesis pendulum: a uniform beam of length 2 l pivoted at the centre (l_c = l).

        Parameters
        ----------
        shell_mass, shell_radius, pendulum_mass, gravity : float
            As the fields of :class:`SphereParams` [kg, m, kg, m/s^2].
        beam_length : float
            Full beam length 2 l [m]; the COM sits at l = beam_length / 2.

        Raises
        ------
        ParameterError
            Out-of-range values, or a beam longer than the shell radius (it must fit inside).

        """
        if not beam_length <= shell_radius:
            raise ParameterError(f'uniform_beam: beam_length = {beam_length} m must not exceed '
                                 f'shell_radius = {shell_radius} m (the beam hangs from the '
                                 f'centre inside the shell)')
        return cls(shell_mass=shell_mass, shell_radius=shell_radius,
                   pendulum_mass=pendulum_mass, pendulum_com=beam_length / 2.0,
                   pendulum_inertia_transverse=pendulum_mass * beam_length ** 2 / 12.0,
                   pendulum_inertia_axial=0.0, gravity=gravity)

    @classmethod
    def point_mass(cls, shell_mass: float = 1.0, shell_radius: float = 0.1,
                   pendulum_mass: float = 1.5, pendulum_com: float = 0.04,
                   gravity: float = 9.81) -> SphereParams:
        """Build a point-mass pendulum bob at distance ``pendulum_com`` [m] (J_t = J_a = 0)."""
        return cls(shell_mass=shell_mass, shell_radius=shell_radius,
                   pendulum_mass=pendulum_mass, pendulum_com=pendulum_com,
                   pendulum_inertia_transverse=0.0, pendulum_inertia_axial=0.0,
                   gravity=gravity)

    @property
    def shell_inertia(self) -> float:
        """Central inertia of the thin shell, (2/3) m R^2 [kg m^2]."""
        return 2.0 / 3.0 * self.shell_mass * self.shell_radius ** 2

    def hoop(self) -> HoopParams:
        """Reduced hoop-pendulum parameters (THESIS_NOTES Sec. 2), exact in straight rolling."""
        m, R, mp, lc = self.shell_mass, self.shell_radius, self.pendulum_mass, self.pendulum_com
        J_o = self.shell_inertia
        return HoopParams(J_o=J_o, J_c=J_o + (m + mp) * R ** 2,
                          J_p=self.pendulum_inertia_transverse + mp * lc ** 2,
                          m_p=mp, l=lc, R=R, g=self.gravity)

    def scaled(self, mass_factor: float = 1.0, inertia_factor: float = 1.0) -> SphereParams:
        """Return a copy with masses and inertias multiplied by factors (model mismatch)."""
        return SphereParams(
            shell_mass=self.shell_mass * mass_factor, shell_radius=self.shell_radius,
            pendulum_mass=self.pendulum_mass * mass_factor, pendulum_com=self.pendulum_com,
            pendulum_inertia_transverse=self.pendulum_inertia_transverse * inertia_factor,
            pendulum_inertia_axial=self.pendulum_inertia_axial * inertia_factor,
            gravity=self.gravity)


def _vec(name: str, value: ArrayLike, n: int) -> NDArray[np.float64]:
    """Return ``value`` as a contiguous finite float array of shape (n,) or raise."""
    arr = np.ascontiguousarray(value, dtype=float)
    if arr.shape != (n,):
        raise InvalidInputError(f'{name} must have shape ({n},), got {arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f'{name} must be finite, got {arr}')
    return arr


@dataclass(frozen=True)
class SphereState:
    """
    State of the robot (layout in the module docstring).

    Attributes
    ----------
    position : ndarray, shape (2,)
        Shell centre (x, y) in the floor frame [m].
    quaternion : ndarray, shape (4,)
        Shell orientation, scalar-last (x, y, z, w), shell -> floor; normalised on creation.
    omega : ndarray, shape (3,)
        Shell angular velocity in floor axes [rad/s].
    q : ndarray, shape (2,)
        Gimbal angles (q1, q2) [rad].
    q_dot : ndarray, shape (2,)
        Gimbal rates [rad/s].

    """

    position: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    quaternion: NDArray[np.float64] = field(
        default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    omega: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    q: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    q_dot: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self) -> None:
        object.__setattr__(self, 'position', _vec('position', self.position, 2))
        quat = _vec('quaternion', self.quaternion, 4)
        norm = float(np.linalg.norm(quat))
        if not 0.5 < norm < 1.5:
            raise InvalidInputError(f'quaternion must be (nearly) unit, got norm {norm:.3g}')
        object.__setattr__(self, 'quaternion', quat / norm)
        object.__setattr__(self, 'omega', _vec('omega', self.omega, 3))
        object.__setattr__(self, 'q', _vec('q', self.q, 2))
        object.__setattr__(self, 'q_dot', _vec('q_dot', self.q_dot, 2))
        if abs(math.cos(float(self.q[1]))) < 1e-6:
            raise InvalidInputError(f'q2 = {self.q[1]:.6g} rad is at the gimbal singularity')

    def to_array(self) -> NDArray[np.float64]:
        """Return the 13-element state array (layout in the module docstring)."""
        return np.concatenate([self.position, self.quaternion, self.omega, self.q, self.q_dot])

    @classmethod
    def from_array(cls, x: ArrayLike) -> SphereState:
        """
        Build from a 13-element state array (layout in the module docstring).

        Raises
        ------
        InvalidInputError
            Wrong shape, non-finite values, or a quaternion far from unit norm.

        """
        arr = np.asarray(x, dtype=float)
        if arr.shape != (STATE_SIZE,):
            raise InvalidInputError(f'state must have shape ({STATE_SIZE},), got {arr.shape}')
        return cls(position=arr[POS], quaternion=arr[QUAT], omega=arr[OMEGA], q=arr[Q],
                   q_dot=arr[QDOT])

    @classmethod
    def at_rest(cls, x: float = 0.0, y: float = 0.0,
                quaternion: ArrayLike = (0.0, 0.0, 0.0, 1.0)) -> SphereState:
        """
        Robot at rest at (x, y) [m] with the given shell orientation, pendulum hanging.

        Hanging straight down means the pendulum's body axis is -z in the floor frame, which
        for a rotated shell is a non-zero gimbal angle; it is computed here.
        """
        quat = _vec('quaternion', quaternion, 4)
        quat = quat / np.linalg.norm(quat)
        # the downward vertical in shell axes, R^T (-z) = -(third row of R)
        q = gimbal_from_direction(-quats_to_matrices(quat)[2])
        return cls(position=np.array([x, y], dtype=float), quaternion=quat, q=q)
