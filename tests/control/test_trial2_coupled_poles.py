"""How far the decentralized full-state design (4.42) is from its asked poles on a coupled arm
(user trial 2, Q2; docs/control.md section 4): planar2, gravity and friction off, the closed-loop
eigenvalues of the plant linearized with the controller (central differences, control_support) and,
independently, of the coupled linear error model written out here, agree; against the asked
per-joint roots the slowest real part is a factor 1.6–3 slower and a lightly damped pair appears."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.control import FullStateFeedback, FullStateGains

from control_support import closed_loop_matrix, without_gravity


def coupled_linear_model(robot, g: FullStateGains, q) -> np.ndarray:
    """A of the coupled linearization at rest, link-side motor angle θ = q_m/r, J = r²J_m:
    M_r q̈ = K(θ − q), J θ̈ = −K(θ − q) − K̂_v θ̇ − K̂_i θ − K̂_s(θ − q) − K̂_r q̇ (the law (4.39)/(4.40)
    with e_m = −rθ, e_r = −q about the rest reference), states (q, q̇, θ, θ̇)."""
    d = robot.drive
    r, k, J = d.gear_ratio, d.stiffness, d.reflected_inertia
    kv, ki, ks, kr = r**2 * g.kv, r**2 * g.ki, r * g.ks, r * g.kr
    n = robot.dof
    minv = np.linalg.inv(robot.link_mass_matrix(q))
    K, I, Z = np.diag(k), np.eye(n), np.zeros((n, n))
    link = np.hstack([-minv @ K, Z, minv @ K, Z])
    motor = np.hstack([np.diag((k + ks) / J), np.diag(-kr / J), np.diag(-(k + ks + ki) / J), np.diag(-kv / J)])
    return np.vstack([np.hstack([Z, I, Z, Z]), link, np.hstack([Z, Z, Z, I]), motor])


def pairs_damping(eigs):
    return [-e.real / abs(e) for e in eigs if e.imag > 1e-9 * abs(e)]


@pytest.mark.parametrize("case, q, design, slower, zeta_below", [
    ("home, 5 Hz", "home", lambda r, q: FullStateGains.by_bandwidth(r, q, 5.0, 0.7, 2.5), 1.4, 0.45),
    ("trial", [0.6, -0.9], lambda r, q: FullStateGains.by_polynomial(r, q, np.poly([-50, -60, -100, -120])), 2.5, 0.2),
])
def test_coupling_moves_the_decentralized_poles(planar2, case, q, design, slower, zeta_below):
    robot = without_gravity(planar2)
    q = robot.configuration(q) if isinstance(q, str) else np.asarray(q, dtype=float)
    g = design(robot, q)
    A, resid = closed_loop_matrix(robot, FullStateFeedback(robot, g, friction=False), q)
    assert resid < 1e-9
    eigs = np.linalg.eigvals(A)
    mine = np.linalg.eigvals(coupled_linear_model(robot, g, q))
    # the finite-difference linearization and the written-out model: the same loop
    assert np.abs(np.sort_complex(eigs) - np.sort_complex(mine)).max() < 1e-4 * np.abs(mine).max()
    # with M_r diagonal the written-out model has exactly the asked roots (the design is right per joint)
    asked = np.concatenate([np.roots(c) for c in g.characteristic(robot, q)])
    m = robot.link_mass_matrix(q)

    class Diagonal:
        dof, drive = robot.dof, robot.drive

        @staticmethod
        def link_mass_matrix(_):
            return np.diag(np.diag(m))

    dec = np.linalg.eigvals(coupled_linear_model(Diagonal, g, q))
    assert np.abs(np.sort_complex(dec) - np.sort_complex(asked)).max() < 1e-6 * np.abs(asked).max()
    # coupled: stable, but the slowest real part is `slower` times slower than asked, and a pair is
    # damped less than zeta_below (docs/control.md section 4 gives the measured figures)
    assert eigs.real.max() < 0
    assert asked.real.max() / eigs.real.max() > slower
    assert min(pairs_damping(eigs)) < zeta_below
    assert min(pairs_damping(asked) or [1.0]) >= 0.7 - 1e-9  # asked: ζ = 0.7 pairs or real roots


if __name__ == "__main__":  # the figures of docs/control.md section 4
    import pitom

    base = without_gravity(pitom.load_robot("planar2"))
    for label, q, design in [
        ("by_bandwidth(5 Hz, 0.7, 2.5), home", base.configuration("home"),
         lambda r, q: FullStateGains.by_bandwidth(r, q, 5.0, 0.7, 2.5)),
        ("by_bandwidth(5 Hz), q = [0.6, -0.9]", np.array([0.6, -0.9]), lambda r, q: FullStateGains.by_bandwidth(r, q, 5.0)),
        ("by_polynomial(poly([-50, -60, -100, -120])), q = [0.6, -0.9]", np.array([0.6, -0.9]),
         lambda r, q: FullStateGains.by_polynomial(r, q, np.poly([-50, -60, -100, -120]))),
    ]:
        g = design(base, q)
        eigs = np.linalg.eigvals(closed_loop_matrix(base, FullStateFeedback(base, g, friction=False), q)[0])
        asked = np.concatenate([np.roots(c) for c in g.characteristic(base, q)])
        print(label)
        print("  asked  ", np.round(np.sort_complex(asked), 1))
        print("  coupled", np.round(np.sort_complex(eigs), 1))
        print(f"  slowest Re asked/coupled {asked.real.max() / eigs.real.max():.2f}, least zeta {min(pairs_damping(eigs)):.3f}")
