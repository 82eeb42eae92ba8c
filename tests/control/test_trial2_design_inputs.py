"""The controllers' design inputs (user trial 2, D6/D7): an unstable target polynomial, a polynomial
of the wrong kind (complex, wrong length, a string, non-finite) and out-of-range bandwidths are a
ControlDesignError naming the argument — never accepted gains of an unstable or NaN design."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from pitom.control import (
    CascadedPD,
    CascadedPDGains,
    CompositeGains,
    CompositeSPC,
    FSPC,
    FullStateFeedback,
    FullStateGains,
    LinkObserver,
    SPCGains,
)
from pitom.control._checks import hurwitz_quartic, unstable_roots
from pitom.errors import ControlDesignError, PitomError


@pytest.fixture(autouse=True)
def _warnings_are_errors():
    # a ComplexWarning or an overflow RuntimeWarning on the way is a defect of its own
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


@pytest.fixture(scope="module")
def arm(planar2):
    return planar2, planar2.configuration("home")


# ---------------------------------------------------------------- D6: Hurwitz, not just positive


@pytest.mark.parametrize("coeffs, shown", [
    (np.real(np.poly([0.5 + 30j, 0.5 - 30j, -60, -80])), "0.5"),  # the trial's: positive coefficients, unstable pair
    ([1.0, 1.0, 1.0, 1.0, 1.0], "0.309"),  # roots 0.309 ± 0.951j
])
def test_positive_but_unstable_target_is_refused_naming_its_roots(arm, coeffs, shown):
    robot, q = arm
    assert np.all(np.asarray(coeffs)[1:] > 0)  # the old check passed these
    with pytest.raises(ControlDesignError, match="not Hurwitz") as exc:
        FullStateGains.by_polynomial(robot, q, coeffs)
    assert shown in str(exc.value) and "by_polynomial" in str(exc.value)
    with pytest.raises(ControlDesignError, match="not Hurwitz") as exc:
        SPCGains.from_polynomial(coeffs)
    assert shown in str(exc.value)


def _seeded_quartics(seed, count=400):
    """Monic quartics from random roots (two pairs or real roots) with the largest real part either
    clearly left (≤ −1 % of the root scale) or clearly right (≥ +1 %) of the imaginary axis."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        scale = 10 ** rng.uniform(0, 3)
        roots = []
        for _ in range(2):
            re, im = rng.uniform(-1, 0.3) * scale, rng.uniform(0, 2) * scale
            roots += [complex(re, im), complex(re, -im)] if rng.random() < 0.6 else [re, rng.uniform(-1, 0.3) * scale]
        worst = max(r.real for r in np.asarray(roots, dtype=complex))
        if abs(worst) < 0.01 * scale:
            continue  # the knife edge: not a contract of either test
        out.append((np.real(np.poly(roots)), worst < 0))
    return out


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_hurwitz_decision_agrees_with_np_roots_on_both_sides(seed):
    stable_seen = unstable_seen = 0
    for c, stable in _seeded_quartics(seed):
        assert (unstable_roots(c) is None) == stable, (c, np.roots(c))
        # and the classification np.roots makes of the polynomial itself (it is the reconstructed one)
        assert (np.roots(c).real.max() < 0) == stable
        stable_seen += stable
        unstable_seen += not stable
    assert stable_seen > 50 and unstable_seen > 50


@pytest.mark.parametrize("seed", [4, 5])
def test_full_state_gains_exist_exactly_for_hurwitz_targets(arm, seed):
    """Seeded targets on both sides: the stable ones are placed (the decentralized (4.42) of every joint
    has the asked roots), the unstable ones are refused."""
    robot, q = arm
    for c, stable in _seeded_quartics(seed, 60):
        if stable:
            g = FullStateGains.by_polynomial(robot, q, c)
            np.testing.assert_allclose(g.characteristic(robot, q), np.broadcast_to(c, (2, 5)), rtol=1e-9)
            s = SPCGains.from_polynomial(c)
            assert s.stable
        else:
            with pytest.raises(ControlDesignError, match="not Hurwitz"):
                FullStateGains.by_polynomial(robot, q, c)
            with pytest.raises(ControlDesignError, match="not Hurwitz"):
                SPCGains.from_polynomial(c)


def test_per_joint_rows_name_the_unstable_joint(arm):
    robot, q = arm
    good = np.poly([-50, -60, -100, -120])
    with pytest.raises(ControlDesignError, match=r"joint 2"):
        FullStateGains.by_polynomial(robot, q, np.stack([good, [1.0, 1.0, 1.0, 1.0, 1.0]]))
    g = FullStateGains.by_polynomial(robot, q, np.stack([good, good]))
    assert np.all(np.isfinite(g.kv))


# ---------------------------------------------------------------- D7: the wrong kind of input


@pytest.mark.parametrize("coeffs, match", [
    (np.poly([-50 + 10j, -50, -100, -100]), "conjugate"),  # complex coefficients: imaginary parts not dropped
    ([1.0, 2.0, 3.0, 4.0], r"shape \(4,\)"),
    ([1.0, 2.0, 3.0, 4.0, 5.0, 6.0], r"shape \(6,\)"),
    ("1 2 3 4 5", "real numbers"),
    ([1.0, np.nan, 3.0, 4.0, 5.0], "finite"),
    ([1.0, np.inf, 3.0, 4.0, 5.0], "finite"),
    ([2.0, 1.0, 1.0, 1.0, 1.0], "monic"),
    (np.ones((3, 5)), r"shape \(3, 5\)"),
    ([[1, 2], [3]], "not an array"),
])
def test_wrong_kind_of_polynomial_is_a_typed_error(arm, coeffs, match):
    robot, q = arm
    with pytest.raises(ControlDesignError, match=match):
        FullStateGains.by_polynomial(robot, q, coeffs)
    with pytest.raises(ControlDesignError, match=match.replace(r"\(3, 5\)", "")):
        SPCGains.from_polynomial(coeffs)


def test_conjugate_poles_as_complex_dtype_with_zero_imaginary_part_are_accepted(arm):
    robot, q = arm
    c = np.poly([-50 + 10j, -50 - 10j, -100, -120]).astype(complex)
    g = FullStateGains.by_polynomial(robot, q, c)
    np.testing.assert_allclose(np.sort_complex(np.roots(g.characteristic(robot, q)[0])),
                               np.sort_complex(np.array([-120, -100, -50 - 10j, -50 + 10j])), rtol=1e-9)


BAD_NUMBERS = [0.0, -5.0, math.inf, -math.inf, math.nan, "7", None, True, 1 + 2j, [7.0]]


@pytest.mark.parametrize("bad", BAD_NUMBERS)
def test_bandwidths_must_be_finite_positive_real_numbers(arm, bad):
    robot, q = arm
    calls = {
        "FullStateGains.by_bandwidth": lambda: FullStateGains.by_bandwidth(robot, q, bad),
        "SPCGains.design": lambda: SPCGains.design(bad),
        "CompositeGains.design": lambda: CompositeGains.design(robot, q, bad),
        "velocity_bandwidth": lambda: CascadedPDGains.by_bandwidth(robot, q, velocity_bandwidth=bad),
        **({} if bad is None else {  # None is position_bandwidth's default (half the lowest locked-motor mode)
            "position_bandwidth": lambda: CascadedPDGains.by_bandwidth(robot, q, position_bandwidth=bad)}),
        "LinkObserver": lambda: LinkObserver(robot, bandwidth=bad),
    }
    for where, call in calls.items():
        with pytest.raises(ControlDesignError, match="bandwidth") as exc:
            call()
        assert where.split(".")[0] in str(exc.value) or where in str(exc.value), (where, str(exc.value))


@pytest.mark.parametrize("bad", [-5.0, math.nan, math.inf, "x"])
def test_integral_bandwidth_must_be_finite_and_not_negative(arm, bad):
    robot, q = arm
    with pytest.raises(ControlDesignError, match="integral_bandwidth"):
        CascadedPDGains.by_bandwidth(robot, q, integral_bandwidth=bad)


def test_integral_bandwidth_zero_and_positive_still_design(arm):
    robot, q = arm
    assert np.all(CascadedPDGains.by_bandwidth(robot, q).ki == 0)
    g = CascadedPDGains.by_bandwidth(robot, q, integral_bandwidth=5.0)
    np.testing.assert_allclose(g.ki, 2 * np.pi * 5.0)


@pytest.mark.parametrize("name, value", [("zeta", 0.0), ("zeta", 1.5), ("zeta", math.nan), ("a", 0.0),
                                         ("a", math.inf), ("a", math.nan), ("zeta", "0.7")])
def test_zeta_and_a_are_checked_everywhere(arm, name, value):
    robot, q = arm
    kw = {name: value}
    for call in (lambda: FullStateGains.by_bandwidth(robot, q, 5.0, **kw), lambda: SPCGains.design(5.0, **kw),
                 lambda: CompositeGains.design(robot, q, 10.0, **kw)):
        with pytest.raises(ControlDesignError, match=name):
            call()


def test_unknown_gain_method_is_a_typed_error():
    with pytest.raises(ControlDesignError, match="method .*'nope'"):
        SPCGains.design(7.0, method="nope")


def test_an_overflowing_design_is_refused_not_inf(arm):
    robot, q = arm
    for call in (lambda: FullStateGains.by_bandwidth(robot, q, 1e100), lambda: SPCGains.design(1e100)):
        with pytest.raises(ControlDesignError):
            call()


@pytest.mark.parametrize("q_bad", [[0.0], [0.0, 0.0, 0.0], [0.0, math.nan], "home"])
def test_design_configuration_is_checked(arm, q_bad):
    robot, _ = arm
    for call in (lambda: FullStateGains.by_bandwidth(robot, q_bad, 5.0),
                 lambda: CompositeGains.design(robot, q_bad, 10.0),
                 lambda: CascadedPDGains.by_bandwidth(robot, q_bad)):
        with pytest.raises(ControlDesignError, match="q must be"):
            call()


def test_observer_inputs(arm):
    robot, q = arm
    for kw, match in [({"damping": 0.0}, "damping"), ({"damping": math.inf}, "damping"),
                      ({"period": math.inf}, "period"), ({"period": -1e-3}, "period"),
                      ({"initial": ([0.0], [0.0, 0.0])}, "q_hat"), ({"initial": (q, [0.0, math.nan])}, "p_hat"),
                      ({"initial": 3.0}, "initial")]:
        with pytest.raises(ControlDesignError, match=match):
            LinkObserver(robot, **kw)
    obs = LinkObserver(robot, initial=(q, np.zeros(2)))
    np.testing.assert_array_equal(obs.initial[0], q)


def test_controllers_check_their_gains(arm):
    robot, q = arm
    with pytest.raises(ControlDesignError, match="FullStateGains"):
        FullStateFeedback(robot, SPCGains.design(5.0))
    with pytest.raises(ControlDesignError, match="CascadedPDGains"):
        CascadedPD(robot, FullStateGains.by_bandwidth(robot, q, 5.0))
    with pytest.raises(ControlDesignError, match="CompositeGains"):
        CompositeSPC(robot, SPCGains.design(5.0))
    cg = CompositeGains.design(robot, q, 10.0)
    bad = CompositeGains(kp=cg.kp, kd=cg.kd, lp=np.array([np.nan, 1.0]), ld=cg.ld)
    with pytest.raises(ControlDesignError, match="lp"):
        CompositeSPC(robot, bad)
    sg = SPCGains.design(5.0)
    with pytest.raises(ControlDesignError, match="kp"):
        FSPC(robot, SPCGains(kp=math.nan, kd=sg.kd, lp=sg.lp, ld=sg.ld, method=sg.method, omega_s=sg.omega_s,
                             zeta=sg.zeta, a=sg.a))
    for joints in (["a"], [0.5], 7):
        with pytest.raises(ControlDesignError, match="joints"):
            FSPC(robot, sg, joints=joints, pd_gains=CascadedPDGains.by_bandwidth(robot, q))
    for period in (math.inf, 0.0, "4e-4"):
        with pytest.raises(ControlDesignError, match="period"):
            FullStateFeedback(robot, FullStateGains.by_bandwidth(robot, q, 5.0), period=period)
        with pytest.raises(ControlDesignError, match="period"):
            CascadedPD(robot, CascadedPDGains.by_bandwidth(robot, q), period=period)


def test_every_refusal_is_a_pitom_error(arm):
    robot, q = arm
    with pytest.raises(PitomError):
        hurwitz_quartic("here", "c", object())
