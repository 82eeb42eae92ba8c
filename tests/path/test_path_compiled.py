"""The compiled Cartesian evaluation (pitom.path._compiled) against the Pinocchio implementation it
replaces on OPW arms (kept as the fallback), and its error paths. Seeded."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import pitom.robot.ik as IK
from pitom.errors import PathError
from pitom.path import CartesianLine, _compiled, blend
from pitom.path.cartesian import _LOOP_MAX

from robot_variants_support import unaligned_twin


def _python(seg):
    ref = copy.copy(seg)
    ref._prm = None
    return ref


def _close(a, b, tol):
    """Each of q, f', f'' within tol relative to that quantity's size (max norm)."""
    for x, y, name in zip(a, b, ("q", "f'", "f''")):
        scale = max(np.abs(y).max(), 1e-300)
        assert np.abs(np.asarray(x) - np.asarray(y)).max() <= tol * scale, (name, np.abs(x - y).max(), scale)


def test_constants_equal_the_python_ones():
    assert _compiled.VERIFY_TOL == IK._VERIFY_TOL
    assert _compiled.TWO_PI == IK.TWO_PI


def test_compiled_where_it_applies(robots, gen):
    rng = np.random.default_rng(70)
    for name in ("puma560", "heavy6"):
        for kind in ("line", "arc", "bezier2"):
            assert gen.random_segment(kind, robots[name], rng)._prm is not None
    assert gen.random_segment("line", robots["planar2"], rng)._prm is None  # planar 2R IK: Python
    seg = gen.random_segment("line", robots["heavy6"], rng)
    dls = CartesianLine(robots["heavy6"], seg.pose(0.0), seg.pose(1.0), seg.q_start, method=IK.IKMethod.DLS)
    assert dls._prm is None  # damped least squares: Python


@pytest.mark.parametrize("name", ["puma560", "heavy6"])
@pytest.mark.parametrize("kind", ["line", "arc", "bezier2", "bezier3"])
def test_compiled_evaluate_equals_the_pinocchio_path(robots, gen, name, kind):
    """Scalar s: 1e-12 relative to the one-point Pinocchio path (the same formulas, other rounding);
    arrays: the scalar results point by point exactly (the same kernel), and the vectorized Pinocchio path."""
    robot = robots[name]
    rng = np.random.default_rng(71)
    seg = gen.random_segment(kind, robot, rng)
    ref = _python(seg)
    s = np.concatenate([[0.0, 1.0, 1e-12, 1.0 - 1e-12], rng.uniform(0, 1, 30)])
    for x in s.tolist():
        got = seg.evaluate(x)
        assert all(type(a) is np.ndarray and a.shape == (robot.dof,) for a in got)
        _close(got, ref._evaluate1(x), 1e-12)
    arr = seg.evaluate(s)
    assert all(a.shape == (s.size, robot.dof) and a.flags.c_contiguous for a in arr)
    _close(arr, ref.evaluate(s), 1e-12 if kind in ("line", "arc") else 1e-11)
    for k in range(0, s.size, 5):
        _close([a[k] for a in arr], seg.evaluate(float(s[k])), 0.0)  # the same kernel per point
    few = s[:_LOOP_MAX]
    small = seg.evaluate(few)
    for k in range(few.size):  # up to _LOOP_MAX points: the scalar results exactly
        assert all(np.array_equal(a[k], b) for a, b in zip(small, seg.evaluate(float(few[k]))))
    # the allocation-free one-point kernel (the planner's driver calls it) on a reused scratch full of NaN: the
    # array kernel's numbers exactly
    kargs = seg.compiled_args()  # None for the pose laws evaluated in Python first
    parent, geom, prm, grid_s, grid_q = kargs if kargs is not None else (None,) * 5
    work, piv = np.full(_compiled.cart_work_size(robot.dof), np.nan), np.zeros(6, dtype=np.int64)
    qv = np.full((3, robot.dof), np.nan)
    for k in range(0, s.size if kargs is not None else 0, 3):
        code, _ = _compiled.cartesian_point(float(s[k]), 0, parent, geom, prm, _compiled.NO_GEO, grid_s, grid_q, work,
                                            piv, qv[0], qv[1], qv[2])
        assert code == 0 and all(np.array_equal(a[k], b) for a, b in zip(arr, qv))
    sub = seg.sub(0.2, 0.7)  # a sub-segment is compiled too
    assert sub._prm is not None
    _close(sub.evaluate(0.4), _python(sub)._evaluate1(0.4), 1e-12)
    assert np.abs(sub.evaluate(0.4)[0] - seg.evaluate(0.2 + 0.4 * 0.5)[0]).max() <= 1e-9


def test_compiled_blend_transition_equals_the_pinocchio_path(robots, gen):
    """Blend transitions: arc or Bézier position with the superposed orientation (the kernel's ORIENT_SUPERPOSED)."""
    robot = robots["puma560"]
    rng = np.random.default_rng(72)
    n = 0
    for kinds in (("line", "line"), ("line", "arc")):
        a, b = gen.random_pair(*kinds, robot, rng)
        _, trans, _, _ = blend(a, b, 0.02)
        assert trans._prm is not None and not trans._given and trans.compiled_args() is not None
        assert trans._prm[1] == _compiled.ORIENT_SUPERPOSED
        ref = _python(trans)
        for x in np.linspace(0.0, 1.0, 9).tolist():
            _close(trans.evaluate(x), ref._evaluate1(x), 1e-12)
        s = np.linspace(0.0, 1.0, 25)
        _close(trans.evaluate(s), ref.evaluate(s), 1e-11)
        n += 1
    assert n == 2


@pytest.mark.parametrize("kind", ["line", "arc"])
def test_compiled_derivatives_by_finite_differences(robots, gen, kind):
    """f' and f'' of the compiled path against central differences of its own f (5.3)."""
    robot = robots["puma560"]
    seg = gen.random_segment(kind, robot, np.random.default_rng(73))
    for s in (0.2, 0.5, 0.8):
        fd1, fd2 = gen.fd_derivatives(seg, s)
        _, dq, ddq = seg.evaluate(s)
        assert np.abs(dq - fd1).max() <= 1e-8 * max(1.0, np.abs(dq).max())
        assert np.abs(ddq - fd2).max() <= 1e-5 * max(1.0, np.abs(ddq).max())


def _perturbed(seg, index, factor, shift=0.0):
    """seg with one entry of its kernel data changed (a deliberately wrong OPW parameter)."""
    bad = copy.copy(seg)
    parent, geom, prm = seg._kargs
    prm = prm.copy()
    prm[index] = prm[index] * factor + shift
    bad._kargs = (parent, geom, prm)
    bad._memo = {}  # its own scalar memo (copy.copy shares the original's: a value evaluated before would hide the change)
    return bad


def test_compiled_errors_name_s(robots, gen, monkeypatch):
    seg = gen.random_segment("line", robots["puma560"], np.random.default_rng(74))
    # a wrong wrist offset c4 (prm[16 + 6]) by 0.1 mm: the IK solution misses the pose, the fk check catches it
    off = _perturbed(seg, 16 + 6, 1.0, 1e-4)
    with pytest.raises(PathError, match=r"at s = 0\.3: the IK solution misses the pose \(fk residual [0-9.e-]+ m/rad\)"):
        off.evaluate(0.3)
    with pytest.raises(PathError, match=r"at s = 0: the IK solution misses"):
        off.evaluate(np.linspace(0.0, 1.0, 20))
    # a short upper arm c2 (prm[16 + 4]): the pose is out of reach on the branch
    short = _perturbed(seg, 16 + 4, 0.2)
    with pytest.raises(PathError, match=r"at s = 0\.7: the pose is unreachable between the checked points"):
        short.evaluate(0.7)
    # a singular J (code 3, the detail its LU pivot ratio; the real cases in test_near_singular_jacobian_raises)
    real = _compiled.cartesian_points

    def singular(s, *args):
        code, k, detail, out = real(s, *args)
        return 3, s.size - 1, 3e-12, out

    monkeypatch.setattr(_compiled, "cartesian_points", singular)
    with pytest.raises(PathError, match=r"at s = 0\.3: the Jacobian is singular or nearly so \(LU pivot ratio "
                                        r"min\|U_jj\|/max\|U_jj\| = 3\.00e-12 < 1e-10"):
        seg.evaluate(0.3)
    with pytest.raises(PathError, match=r"at s = 1: the Jacobian is singular"):
        seg.evaluate(np.linspace(0.0, 1.0, 9))


def test_compiled_arrays_reject_bad_s_as_check_s_does(robots, gen):
    """float64 arrays skip check_s (the kernel tests 0 ≤ s ≤ 1); a bad entry raises check_s' PathError
    naming its index; other arrays (non-contiguous, other dtypes, lists) go through check_s first."""
    seg = gen.random_segment("line", robots["puma560"], np.random.default_rng(75))
    s = np.linspace(0.0, 1.0, 9)
    for bad, msg in ((np.nan, r"s\[4\] is nan"), (np.inf, r"s\[4\] is inf"), (-1e-12, r"s\[4\] = .*-1e-12\)? is outside"),
                     (1.0 + 1e-12, r"s\[4\] = .*1\.000000000001\)? is outside")):
        x = s.copy()
        x[4] = bad
        with pytest.raises(PathError, match=msg):
            seg.evaluate(x)
    want = seg.evaluate(s)
    for other in (s[::-1][::-1].copy(), np.linspace(0.0, 1.0, 17)[::2], s.astype(np.float32).astype(float), list(s)):
        got = seg.evaluate(other)
        assert all(np.abs(a - b).max() <= 1e-12 * np.abs(b).max() for a, b in zip(got, want))
    assert all(a.shape == (0, 6) for a in seg.evaluate(np.zeros(0)))


def test_other_joint_types_fall_back_to_pinocchio(robots, gen):
    robot = robots["puma560"]
    twin = unaligned_twin(robot)
    seg = gen.random_segment("line", robot, np.random.default_rng(76))
    other = CartesianLine(twin, seg.pose(0.0), seg.pose(1.0), seg.q_start)
    assert IK.solver_for(twin).kind == "opw" and other._prm is None and seg._prm is not None
    for x in (0.0, 0.3, 1.0):
        _close(other.evaluate(x), seg.evaluate(x), 1e-12)
    _close(other.evaluate(np.linspace(0, 1, 11)), seg.evaluate(np.linspace(0, 1, 11)), 1e-11)


def test_a_chain_that_disagrees_with_pinocchio_is_not_used(robots, gen, monkeypatch):
    """The compiled chain is checked against Pinocchio's fk, J and J̇ at the first use per robot (supports()
    sees the joint types only): kernel data that do not describe the robot (a joint placement off by
    1 mm) leave the segment on the Pinocchio path, with its answers."""
    from pitom.robot import _kernels

    robot = robots["puma560"]
    seg = gen.random_segment("line", robot, np.random.default_rng(77))
    real = _kernels.model_arrays

    def arrays(model):
        parent, geom = real(model)
        geom = geom.copy()
        geom[9 * parent.size + 3 * 2] += 1e-3  # joint 3's placement, x
        return parent, geom

    monkeypatch.setattr(_kernels, "model_arrays", arrays)
    twin = _twin(robot)
    other = CartesianLine(twin, seg.pose(0.0), seg.pose(1.0), seg.q_start)
    assert other._kin.fid is not None and other._kin.chain is None and other._prm is None
    for x in (0.0, 0.4, 1.0):
        _close(other.evaluate(x), seg.evaluate(x), 1e-12)


def _twin(robot):
    """The same robot object data under a new Robot (not yet in the per-robot caches)."""
    import pinocchio as pin

    from pitom.robot import Robot

    return Robot(robot.name + "_twin", pin.Model(robot.model), robot._tcp_joint, robot._flange, robot._tool,
                 robot.drive, robot.limits)


def test_near_singular_jacobian_raises(robots):
    """A line starting at the wrist singularity (sin θ5 = 0, construction allowed by singular_tol = 1e-300):
    J's LU has no exactly zero pivot, so before the pivot-ratio test the kernel and LAPACK returned
    |f'| ~ 1e14 without error. Now every path (compiled, one-point and vectorized Pinocchio) raises the
    same PathError naming s while the pivot ratio is below PIVOT_RATIO_MIN, and agrees just outside."""
    robot = robots["puma560"]
    qa = np.array([0.3, -0.4, 0.5, 0.7, 0.0, -0.2])
    qb = qa + np.array([0.2, 0.1, -0.1, 0.3, 0.4, 0.5])
    seg = CartesianLine(robot, robot.fk(qa), robot.fk(qb), qa, singular_tol=1e-300)
    ref = _python(seg)
    assert seg._prm is not None
    msg = r"at s = {}: the Jacobian is singular or nearly so \(LU pivot ratio .*move the path away from the singularity"
    for s, text in ((0.0, "0"), (1e-14, "1e-14"), (1e-10, "1e-10")):
        for path in (seg, ref):
            with pytest.raises(PathError, match=msg.format(text)):
                path.evaluate(s)
    grid = np.linspace(0.0, 1.0, _LOOP_MAX + 3)
    for path in (seg, ref):  # compiled array, vectorized Pinocchio
        with pytest.raises(PathError, match=msg.format("0")):
            path.evaluate(grid)
    # |sin θ5| = 4e-7: above the threshold, but ill-conditioned, the two roundings of f'' differ by 6e-8
    _close(seg.evaluate(1e-6), ref.evaluate(1e-6), 1e-6)
    _close(seg.evaluate(grid[1:]), ref.evaluate(grid[1:]), 1e-11)


def test_read_only_s_uses_the_compiled_specialization(robots, gen):
    """A read-only float64 s is copied: no second numba specialization (0.86 s of compilation each)."""
    seg = gen.random_segment("line", robots["puma560"], np.random.default_rng(78))
    s = np.linspace(0.0, 1.0, 5)
    want = seg.evaluate(s)
    n = len(_compiled.cartesian_points.signatures)
    ro = s.copy()
    ro.setflags(write=False)
    got = seg.evaluate(ro)
    assert len(_compiled.cartesian_points.signatures) == n
    assert all(np.array_equal(a, b) for a, b in zip(got, want))
    assert not ro.flags.writeable and np.array_equal(ro, s)


def _python_check(monkeypatch):
    """Force the Python construction check (and evaluation) on OPW arms: no compiled segment data."""
    monkeypatch.setattr(CartesianLine, "_compiled_data", lambda self: None)


_Q_WRIST = np.array([0.2, 0.7, -2.5, 0.4, 0.0, 0.3])  # puma560 with joint 5 at 0


def _shifted(X, d):
    Y = X.copy()
    Y[:3, 3] += d
    return Y


def _failing_lines(robot):
    """(X0, X1, q0, options) of lines that fail each test of the construction check on puma560."""
    Xs = robot.fk(_Q_WRIST)
    X0 = _shifted(Xs, [-0.05, 0.0, 0.0])
    q_range = np.array([0.2, 0.7, -2.5, 0.4, 1.6, 0.3])
    q_end = q_range.copy()
    q_end[4] = 1.9  # beyond the +100° limit of joint 5
    q_ok = np.array([0.1, 0.6, -2.4, 0.3, 1.0, 0.2])
    return {
        "singularity": (X0, _shifted(Xs, [0.05, 0.0, 0.0]), IK.ik(robot, X0, _Q_WRIST), {}),
        "joint range": (robot.fk(q_range), robot.fk(q_end), q_range, {}),
        "workspace": (robot.fk(q_ok), _shifted(robot.fk(q_ok), [3.0, 0.0, 0.0]), q_ok, {}),
        "start pose": (robot.fk(q_ok), _shifted(robot.fk(q_ok), [0.05, 0.0, 0.0]), q_ok + 1e-3, {}),
        # a loose margin lets the continuation reach the wrist singularity: the branch test (or the
        # fk check of the solution there) is what fails
        "flip": (X0, _shifted(Xs, [0.05, 0.0, 0.0]), IK.ik(robot, X0, _Q_WRIST), {"singular_tol": 1e-300}),
    }


# not ("flip", lazy): a knot exactly on the wrist singularity, where the Python knot solver takes θ4 = 0 and
# the kernel the previous knot's θ4 (the continuation's): both refuse the line, with other joint values
@pytest.mark.parametrize("case, lazy", [(c, lazy) for c in ("singularity", "joint range", "workspace", "start pose", "flip")
                                        for lazy in (False, True) if (c, lazy) != ("flip", True)])
def test_compiled_construction_check_raises_as_the_python_check(robots, monkeypatch, case, lazy):
    """The one-kernel construction check (_compiled.check_grid) refuses every failing line with the
    message of the Python check (the same test, s and joint), at construction or — lazily — at
    check_dense."""
    robot = robots["puma560"]
    X0, X1, q0, opts = _failing_lines(robot)[case]

    def message():
        try:
            seg = CartesianLine(robot, X0, X1, q0, lazy_check=lazy, **opts)
            seg.check_dense()
        except PathError as exc:
            return str(exc)
        return None

    compiled = message()
    _python_check(monkeypatch)
    python = message()
    assert compiled is not None and compiled == python


def test_compiled_construction_check_keeps_the_python_grid(robots, gen, monkeypatch):
    """On accepted segments the kernel's grid solutions and branch are the Python continuation's
    (to rounding of the same formulas), lazily and densely."""
    rng = np.random.default_rng(75)
    segs = [gen.random_segment("line", robots[name], rng) for name in ("puma560", "heavy6") for _ in range(3)]
    args = [(s.robot, s.pose(0.0), s.pose(1.0), s.q_start) for s in segs]
    compiled = [CartesianLine(*a, lazy_check=lazy) for a in args for lazy in (False, True)]
    _python_check(monkeypatch)
    python = [CartesianLine(*a, lazy_check=lazy) for a in args for lazy in (False, True)]
    for c, p in zip(compiled, python):
        assert c.branch == p.branch and c._grid_s.size == p._grid_s.size
        assert np.abs(c._grid_q - p._grid_q).max() <= 1e-12


@pytest.mark.parametrize("python", [False, True])
def test_dense_check_of_a_small_lazy_grid_makes_the_branch_test(robots, monkeypatch, python):
    """check_dense of a lazy segment whose check_points grid is small (here 9, the lazy knots' size)
    refuses what the construction check without lazy_check refuses: a line on heavy6 that crosses the
    wrist singularity (joint 5 from +0.017 to −0.169 rad) between s = 0 and 0.125. (The Python check
    once took every grid of ≤ 16 points of a lazy segment for its knots and skipped the nearest-branch
    test in check_dense, accepting the line.)"""
    robot = robots["heavy6"]
    q0 = np.array([2.548890912428279, 2.2457772355679673, 0.5385725474828882, -4.910516216860703,
                   0.01657793537027159, 5.7867395631555905])
    q1 = np.array([2.79521687251316, 2.17501761774751, 0.8183928636675404, -4.8886956601091915,
                   -0.1690156378641307, 6.317512282432177])
    X0, X1 = robot.fk(q0), robot.fk(q1)
    if python:
        _python_check(monkeypatch)
    opts = dict(check_points=9, singular_tol=1e-6)
    with pytest.raises(PathError, match="would flip IK branch") as eager:
        CartesianLine(robot, X0, X1, q0, **opts)
    seg = CartesianLine(robot, X0, X1, q0, lazy_check=True, **opts)  # the knots: the kept branch exists
    with pytest.raises(PathError, match="would flip IK branch") as dense:
        seg.check_dense()
    assert str(dense.value) == str(eager.value)


def test_compiled_check_reports_an_fk_miss_before_the_joint_range_as_the_python_check(robots, gen, monkeypatch):
    """The order of the construction check's tests is the Python check's: the fk check of the grid
    solutions before the joint range. The same fault injected into both — the last grid solution's
    joint 5 put 0.5 rad beyond its limit (out of its range, and so off the pose) — gives the same message, the fk
    one, both ways."""
    import pitom.path.cartesian as cart

    robot = robots["puma560"]
    seg = gen.random_segment("line", robot, np.random.default_rng(76))
    args = (robot, seg.pose(0.0), seg.pose(1.0), seg.q_start)
    real_grid, real_cont = _compiled.check_grid, cart.CartesianSegment._continuation

    def faulty_grid(*a):
        code, k, detail, branch, qs, margins, resid, fails, ecode, out = real_grid(*a)
        qs[-1, 4] = robot.limits.q_max[4] + 0.5
        resid[-1] = 1.0
        # (the kernel's verdicts on the fault: both tests fail, so it evaluates no ends)
        return code, k, detail, branch, qs, margins, resid, fails | 2 | 4, -1, out[:, :0]

    def faulty_cont(self, *a):
        qs = real_cont(self, *a)
        qs[-1, 4] = robot.limits.q_max[4] + 0.5
        return qs

    def message():
        with pytest.raises(PathError) as err:
            CartesianLine(*args)
        return str(err.value)

    monkeypatch.setattr(_compiled, "check_grid", faulty_grid)
    compiled = message()
    _python_check(monkeypatch)
    monkeypatch.setattr(cart.CartesianSegment, "_continuation", faulty_cont)
    python = message()
    assert "fk residual" in python and "at s = 1:" in python
    assert compiled.split("(fk residual")[0] == python.split("(fk residual")[0]
