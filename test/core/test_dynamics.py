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
Physics tests of the full 3-D ball-pendulum model (core/dynamics.py).

The model is checked against quantities computed independently here, with plain numpy from the
definitions (rotation matrices, COM velocities, central inertia tensors), not from the model's
formulas:

* the kinetic energy equals 1/2 v^T H v for the generalized speeds v = (omega, q_dot);
* rows 0:3: the angular momentum of the whole robot about the moving contact point, numerically
  differentiated along the model's own x_dot, obeys dL_P/dt = M_P - v_P x p;
* rows 3:5: Lagrange's equations of the true coordinates q1, q2, by finite differences of the
  independent Lagrangian;
* energy is conserved with tau = 0 and changes at the rate tau . q_dot otherwise.
"""

import math

import numpy as np
import pytest
from ros_sphere_robot.core import dynamics as dyn
from ros_sphere_robot.core.errors import InvalidInputError
from ros_sphere_robot.core.kinematics import quat_to_matrix, rot_x, rot_y
from ros_sphere_robot.core.model import SphereParams, SphereState
from ros_sphere_robot.core.simulation import simulate

PARAMS = [
    SphereParams(),
    SphereParams(shell_mass=0.7, shell_radius=0.15, pendulum_mass=2.0, pendulum_com=0.09,
                 pendulum_inertia_transverse=3e-3, pendulum_inertia_axial=1e-3),
    SphereParams.point_mass(pendulum_com=0.06),
]


def random_state(rng, scale=1.5, q_max=0.7):
    """Return a random state away from the gimbal singularity."""
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    return np.concatenate([rng.normal(size=2), quat, scale * rng.normal(size=3),
                           rng.uniform(-q_max, q_max, 2), scale * rng.normal(size=2)])


def frames(p, x):
    """Independent kinematics: centre, pendulum COM, velocities, omega_p, world inertia."""
    R = p.shell_radius
    rot_o = quat_to_matrix(x[2:6])
    rot_p = rot_o @ rot_y(x[9]) @ rot_x(x[10])
    e_p = rot_p @ np.array([0.0, 0.0, -1.0])
    axes = np.column_stack([rot_o[:, 1], rot_o @ rot_y(x[9])[:, 0]])
    omega = x[6:9]
    omega_p = omega + axes @ x[11:13]
    c = np.array([x[0], x[1], R])
    v_c = np.cross(omega, np.array([0.0, 0.0, R]))
    r = c + p.pendulum_com * e_p
    v_r = v_c + np.cross(omega_p, p.pendulum_com * e_p)
    j_p = rot_p @ np.diag([p.pendulum_inertia_transverse, p.pendulum_inertia_transverse,
                           p.pendulum_inertia_axial]) @ rot_p.T
    return c, v_c, r, v_r, omega_p, j_p


def kinetic(p, x):
    """Independent kinetic energy [J]."""
    _, v_c, _, v_r, omega_p, j_p = frames(p, x)
    j_o = 2.0 / 3.0 * p.shell_mass * p.shell_radius ** 2
    return (0.5 * p.shell_mass * v_c @ v_c + 0.5 * j_o * x[6:9] @ x[6:9]
            + 0.5 * p.pendulum_mass * v_r @ v_r + 0.5 * omega_p @ j_p @ omega_p)


def potential(p, x, g):
    """Independent potential energy [J]."""
    c, _, r, _, _, _ = frames(p, x)
    return -(p.shell_mass * c + p.pendulum_mass * r) @ g


def momentum_about_contact(p, x):
    """Angular momentum of shell + pendulum about the geometric contact point (px, py, 0)."""
    c, v_c, r, v_r, omega_p, j_p = frames(p, x)
    contact = np.array([x[0], x[1], 0.0])
    j_o = 2.0 / 3.0 * p.shell_mass * p.shell_radius ** 2
    return (j_o * x[6:9] + p.shell_mass * np.cross(c - contact, v_c)
            + p.pendulum_mass * np.cross(r - contact, v_r) + j_p @ omega_p)


def directional(fun, x, v, eps=1e-5):
    """Central difference of fun along v (4th order)."""
    return (8.0 * (fun(x + eps * v) - fun(x - eps * v))
            - (fun(x + 2 * eps * v) - fun(x - 2 * eps * v))) / (12.0 * eps)


@pytest.mark.parametrize('pi', range(len(PARAMS)))
def test_mass_matrix_is_symmetric_positive_definite_and_gives_kinetic_energy(pi):
    p = PARAMS[pi]
    rng = np.random.default_rng(10 + pi)
    for _ in range(20):
        x = random_state(rng)
        H, _ = dyn.dynamics_blocks(p, x)
        assert np.allclose(H, H.T, rtol=0, atol=1e-15), 'H must be symmetric (Kane form)'
        assert np.linalg.eigvalsh(H).min() > 0.0, 'H must be positive definite off-singularity'
        v = np.concatenate([x[6:9], x[11:13]])
        t_model = 0.5 * v @ H @ v
        t_indep = kinetic(p, x)
        assert t_model == pytest.approx(t_indep, rel=1e-12), (
            'the mass matrix must reproduce the kinetic energy 1/2 v^T H v computed from the '
            'COM velocities and inertia tensors')
        pot = potential(p, x, np.array([0.0, 0.0, -p.gravity]))
        assert dyn.energy(p, x) == pytest.approx(t_indep + pot, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize('pi', range(len(PARAMS)))
def test_moment_balance_about_contact_point_newton_euler(pi):
    # dL_P/dt + v_P x p = (c - P) x m g + (r - P) x m_p g + tau_ext, differentiated numerically
    # along the model's x_dot: checks rows 0:3 and the accelerations they produce.
    p = PARAMS[pi]
    rng = np.random.default_rng(20 + pi)
    g = np.array([0.3, -0.5, -p.gravity])
    for _ in range(10):
        x = random_state(rng)
        tau = rng.normal(size=2) * 0.3
        tau_ext = rng.normal(size=3) * 0.2
        acc = dyn.accelerations(p, x, tau, gravity=g, tau_ext=tau_ext)
        xdot = assemble_xdot(p, x, acc)
        dl = directional(lambda y: momentum_about_contact(p, y), x, xdot)
        c, v_c, r, v_r, _, _ = frames(p, x)
        contact = np.array([x[0], x[1], 0.0])
        p_total = p.shell_mass * v_c + p.pendulum_mass * v_r
        moment = (np.cross(c - contact, p.shell_mass * g)
                  + np.cross(r - contact, p.pendulum_mass * g) + tau_ext)
        residual = dl + np.cross(v_c, p_total) - moment
        scale = 1.0 + np.abs(moment).max()
        assert np.abs(residual).max() < 1e-7 * scale, (
            f'moment balance about the contact point violated: residual {residual}')


@pytest.mark.parametrize('pi', range(len(PARAMS)))
def test_on_a_level_floor_gravity_gives_no_moment_about_the_vertical(pi):
    """
    The vertical row of the contact-point balance holds no gravity: a lean cannot spin.

    On a level floor every gravity moment about the contact point is horizontal, so the z row
    of rows 0:3 is the same with and without gravity while the horizontal rows are not: a
    pendulum lean turns the direction of travel (it precesses the horizontal angular
    momentum) but cannot spin the shell about the vertical; only the pendulum's inertial
    reactions can (issue 16's note).
    """
    p = PARAMS[pi]
    rng = np.random.default_rng(70 + pi)
    tilted = 0.0
    for _ in range(20):
        x = random_state(rng)
        H, h = dyn.dynamics_blocks(p, x)
        H0, h0 = dyn.dynamics_blocks(p, x, gravity=(0.0, 0.0, 0.0))
        np.testing.assert_array_equal(H, H0)
        assert h[2] == pytest.approx(h0[2], rel=1e-12, abs=1e-15)
        tilted = max(tilted, float(np.abs(h[:2] - h0[:2]).max()))
    assert tilted > 1e-3, 'gravity is in the horizontal rows: a lean does make a moment there'


@pytest.mark.parametrize('pi', range(len(PARAMS)))
def test_gimbal_rows_obey_lagrange_equations(pi):
    # q1, q2 are true coordinates and the rolling constraint does not involve them, so
    # d/dt dT/dq_dot - dT/dq + dV/dq = tau holds with T, V computed independently.
    p = PARAMS[pi]
    rng = np.random.default_rng(30 + pi)
    g = np.array([-0.4, 0.2, -p.gravity])
    for _ in range(10):
        x = random_state(rng)
        tau = rng.normal(size=2) * 0.3
        acc = dyn.accelerations(p, x, tau, gravity=g)
        xdot = assemble_xdot(p, x, acc)

        def momentum_q(y):
            out = np.empty(2)
            for k in range(2):
                d = np.zeros(13)
                d[11 + k] = 1e-2  # T is quadratic in q_dot: the central difference is exact
                out[k] = (kinetic(p, y + d) - kinetic(p, y - d)) / 2e-2
            return out

        def lagrangian(y):
            return kinetic(p, y) - potential(p, y, g)

        dpdt = directional(momentum_q, x, xdot)
        dldq = np.empty(2)
        for k in range(2):
            d = np.zeros(13)
            d[9 + k] = 1.0
            dldq[k] = directional(lagrangian, x, d)
        residual = dpdt - dldq - tau
        assert np.abs(residual).max() < 1e-7, (
            f'gimbal equations disagree with the Lagrangian: residual {residual}')


def assemble_xdot(p, x, acc):
    """State derivative from the model's accelerations and the (independent) kinematics."""
    return np.concatenate([[p.shell_radius * x[7], -p.shell_radius * x[6]], _quat_rate(x),
                           acc[:3], x[11:13], acc[3:]])


def _quat_rate(x):
    qx, qy, qz, qw = x[2:6]
    wx, wy, wz = x[6:9]
    return 0.5 * np.array([qw * wx + wy * qz - wz * qy, qw * wy + wz * qx - wx * qz,
                           qw * wz + wx * qy - wy * qx, -(wx * qx + wy * qy + wz * qz)])


def test_state_derivative_layout_and_contact_point_at_rest():
    p = PARAMS[1]
    rng = np.random.default_rng(4)
    for _ in range(10):
        x = random_state(rng)
        tau = rng.normal(size=2)
        xd = dyn.state_derivative(x, tau, p)
        acc = dyn.accelerations(p, x, tau)
        assert np.array_equal(xd[6:9], acc[:3]) and np.array_equal(xd[11:13], acc[3:])
        assert np.array_equal(xd[9:11], x[11:13])
        assert np.allclose(xd[2:6], _quat_rate(x), atol=1e-15)
        v = dyn.contact_point_velocity(p, x, xd)
        assert np.abs(v).max() < 1e-15, f'rolling without slip: contact point velocity {v}'
        # the quaternion rate keeps the norm: d|q|^2/dt = 2 q . q_dot = 0
        assert abs(x[2:6] @ xd[2:6]) < 1e-15


def test_hanging_rest_is_an_equilibrium_for_any_shell_orientation():
    rng = np.random.default_rng(5)
    for p in PARAMS:
        for _ in range(20):
            quat = rng.normal(size=4)
            x = SphereState.at_rest(*rng.normal(size=2), quaternion=quat).to_array()
            if abs(math.cos(x[10])) < 0.05:
                continue
            xd = dyn.state_derivative(x, np.zeros(2), p)
            assert np.abs(xd).max() < 1e-12, f'hanging rest must be an equilibrium: {xd}'
    # and a pendulum held off the vertical is not
    x = SphereState(q=np.array([0.3, 0.0])).to_array()
    assert abs(dyn.state_derivative(x, np.zeros(2), PARAMS[0])[11]) > 1.0


def test_feedforward_torque_round_trip():
    # tau = H[3:] a + h[3:] and tau_ext = H[:3] a + h[:3] must give back the acceleration a.
    p = PARAMS[0]
    rng = np.random.default_rng(6)
    for _ in range(10):
        x = random_state(rng)
        a = rng.normal(size=5)
        H, h = dyn.dynamics_blocks(p, x)
        tau = H[3:] @ a + h[3:]
        residual = H[:3] @ a + h[:3]
        back = dyn.accelerations(p, x, tau, tau_ext=residual)
        assert np.allclose(back, a, rtol=0, atol=1e-9)


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_energy_is_conserved_without_torque(seed):
    rng = np.random.default_rng(100 + seed)
    p = PARAMS[seed % len(PARAMS)]
    x0 = random_state(rng, scale=1.0, q_max=0.5)
    t, xs = simulate(p, x0, None, 5.0, 0.01, method='DOP853', rtol=1e-12, atol=1e-12)
    e = np.array([dyn.energy(p, x) for x in xs])
    e_rest = dyn.energy(p, SphereState.at_rest().to_array())
    drift = np.abs(e - e[0]).max() / (e[0] - e_rest)
    assert drift <= 1e-8, (f'energy above rest must be conserved over 5 s: relative drift '
                           f'{drift:.2e}')


def test_energy_rate_equals_motor_power():
    p = PARAMS[1]
    rng = np.random.default_rng(7)
    g = np.array([0.0, 0.0, -p.gravity])
    # instantaneous: dE/dt along x_dot = tau . q_dot + tau_ext . omega
    for _ in range(10):
        x = random_state(rng)
        tau = rng.normal(size=2) * 0.5
        tau_ext = rng.normal(size=3) * 0.5
        acc = dyn.accelerations(p, x, tau, tau_ext=tau_ext)
        xdot = assemble_xdot(p, x, acc)
        de = directional(lambda y: kinetic(p, y) + potential(p, y, g), x, xdot)
        assert de == pytest.approx(dyn.power(x, tau, tau_ext), rel=1e-7, abs=1e-9)

    # along a trajectory: E(T) - E(0) = integral of tau . q_dot (Simpson, fine samples)
    def torque(t, x):
        return np.array([0.05 * math.sin(3.0 * t), -0.03 * math.cos(2.0 * t)])

    x0 = random_state(rng, scale=1.0, q_max=0.4)
    t, xs = simulate(p, x0, torque, 2.0, 1e-3, method='DOP853', zoh=False)
    pw = np.array([dyn.power(x, torque(tk, x)) for tk, x in zip(t, xs)])
    work = (t[1] - t[0]) / 3.0 * (pw[0] + pw[-1] + 4 * pw[1:-1:2].sum() + 2 * pw[2:-1:2].sum())
    gain = dyn.energy(p, xs[-1]) - dyn.energy(p, xs[0])
    assert gain == pytest.approx(work, rel=1e-8, abs=1e-10), 'dE/dt must equal tau . q_dot'


def test_compiled_fast_path_matches_checked_api():
    p = PARAMS[1]
    model = dyn.CompiledDynamics(p)
    rng = np.random.default_rng(8)
    H = np.empty((5, 5))
    h = np.empty(5)
    for _ in range(5):
        x = random_state(rng)
        tau = rng.normal(size=2)
        H0, h0 = dyn.dynamics_blocks(p, x)
        model.blocks_into(x, H, h)
        assert np.array_equal(H, H0) and np.array_equal(h, h0)
        H1, h1 = model.blocks(x)
        assert np.array_equal(H1, H0) and np.array_equal(h1, h0)
        assert np.array_equal(model.derivative(x, tau), dyn.state_derivative(x, tau, p))
        assert np.array_equal(model.accelerations(x, tau), dyn.accelerations(p, x, tau))
        assert model.energy(x) == dyn.energy(p, x)


def test_inputs_are_validated():
    p = PARAMS[0]
    x = SphereState().to_array()
    with pytest.raises(InvalidInputError, match='x must have shape'):
        dyn.dynamics_blocks(p, x[:12])
    bad = x.copy()
    bad[7] = np.nan
    with pytest.raises(InvalidInputError, match='finite'):
        dyn.state_derivative(bad, np.zeros(2), p)
    with pytest.raises(InvalidInputError, match='tau'):
        dyn.state_derivative(x, np.zeros(3), p)
    with pytest.raises(InvalidInputError, match='SphereParams'):
        dyn.energy('params', x)
    with pytest.raises(InvalidInputError, match='quaternion'):
        dyn.energy(p, np.zeros(13))


def test_pendulum_com_hangs_below_centre_at_rest():
    p = PARAMS[0]
    r = dyn.pendulum_com(p, SphereState.at_rest(0.5, -0.2).to_array())
    assert np.allclose(r, [0.5, -0.2, p.shell_radius - p.pendulum_com], atol=1e-15)
    assert dyn.gravity_of(p).tolist() == [0.0, 0.0, -p.gravity]


def _hat(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def thesis_blocks(p, x, with_omega_x_omega_rel=True):
    """
    Thesis (2.12)-(2.14) literally (inertia J_p about the pivot, rho_c = -R e_z, level floor).

    With the corrections of THESIS_NOTES Sec. 1 (bias beta including omega_o x omega_rel, and
    E^T (h_p + J_p beta)). h_o is read as w_p x J_p w_p - m_p [rho_p x g + rho_c x (w_p x (w_p x
    rho_p))]: our text copy prints '-mp rho_p x g + rho_c x (...)', which lost a bracket.
    """
    R, m, mp, lc = p.shell_radius, p.shell_mass, p.pendulum_mass, p.pendulum_com
    rot_o = quat_to_matrix(x[2:6])
    rot_p = rot_o @ rot_y(x[9]) @ rot_x(x[10])
    E = np.column_stack([rot_o[:, 1], rot_o @ rot_y(x[9])[:, 0]])
    w, qd = x[6:9], x[11:13]
    w_rel = E @ qd
    wp = w + w_rel
    rc = np.array([0.0, 0.0, -R])
    rp = lc * rot_p @ np.array([0.0, 0.0, -1.0])
    jt, ja = p.pendulum_inertia_transverse, p.pendulum_inertia_axial
    jp = rot_p @ np.diag([jt, jt, ja]) @ rot_p.T + mp * (rp @ rp * np.eye(3) - np.outer(rp, rp))
    jc = 2.0 / 3.0 * m * R ** 2 * np.eye(3) - (m + mp) * _hat(rc) @ _hat(rc)
    g = np.array([0.0, 0.0, -p.gravity])
    hoo = jc + jp + mp * (_hat(rp) @ _hat(rc) + _hat(rc) @ _hat(rp))
    hop = jp + mp * _hat(rc) @ _hat(rp)
    centripetal = np.cross(wp, np.cross(wp, rp))
    ho = np.cross(wp, jp @ wp) - mp * (np.cross(rp, g) + np.cross(rc, centripetal))
    hp = np.cross(wp, jp @ wp) - np.cross(rp, mp * g)
    beta = np.cross(E[:, 0], E[:, 1]) * qd[0] * qd[1]
    if with_omega_x_omega_rel:
        beta = beta + np.cross(w, w_rel)
    H = np.zeros((5, 5))
    H[:3, :3] = hoo
    H[:3, 3:] = hop @ E
    H[3:, :3] = (hop @ E).T
    H[3:, 3:] = E.T @ jp @ E
    return H, np.concatenate([ho + hop @ beta, E.T @ (hp + jp @ beta)])


def test_agrees_with_the_corrected_thesis_formulation():
    rng = np.random.default_rng(9)
    for p in PARAMS:
        for _ in range(10):
            x = random_state(rng)
            H, h = dyn.dynamics_blocks(p, x)
            Ht, ht = thesis_blocks(p, x)
            assert np.allclose(H, Ht, rtol=0, atol=1e-14)
            assert np.allclose(h, ht, rtol=0, atol=1e-13), (
                'our Newton-Euler model must equal the corrected (2.12)-(2.14)')


def test_printed_model_without_omega_x_omega_rel_does_not_conserve_energy():
    from scipy.integrate import solve_ivp
    p = PARAMS[0]
    rng = np.random.default_rng(11)
    x0 = random_state(rng, scale=1.0, q_max=0.5)

    def rhs(t, x):
        H, h = thesis_blocks(p, x, with_omega_x_omega_rel=False)
        return assemble_xdot(p, x, np.linalg.solve(H, -h))

    sol = solve_ivp(rhs, (0.0, 1.0), x0, method='DOP853', rtol=1e-10, atol=1e-10)
    e_rest = dyn.energy(p, SphereState.at_rest().to_array())
    drift = abs(dyn.energy(p, sol.y[:, -1]) - dyn.energy(p, x0)) / (dyn.energy(p, x0) - e_rest)
    assert drift > 1e-3, 'without omega_o x omega_rel the printed (2.14) must visibly drift'
