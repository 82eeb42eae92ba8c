"""The compiled chain of a robot: one owner for the numba kernels of :mod:`pitom.robot._kernels`.

The kernels compute the kinematics of (5.3) (TCP pose, J, J̇) and one dynamics evaluation (5.4) of a
chain whose joints all turn about their own z axis (every DH robot). Whether they are used for a robot
is decided here, once per Robot object, and recorded with the reason:

* :class:`KernelBackend` — the choice: ``AUTO`` (the default: the kernels where the model qualifies and
  they agree with Pinocchio), ``COMPILED`` (the kernels, or a :class:`RobotModelError` saying why not)
  or ``PINOCCHIO`` (Pinocchio everywhere; the kernels are not even compiled). A robot carries its
  choice (:attr:`pitom.robot.Robot.kernel_backend`, set with :meth:`pitom.robot.Robot.with_kernel_backend`);
  the consumers follow it: the Cartesian segments of :mod:`pitom.path.cartesian`, the planner's
  :class:`pitom.planning.dynamics.DynamicsEvaluator` and :class:`pitom.sim.ElasticPlant` (whose
  ``backend=`` option, :class:`pitom.sim.plant.PlantBackend`, is this enum; AUTO there defers to the robot).
* :func:`compiled_chain` (``robot.kernels``) — the per-robot :class:`CompiledChain`, whose two
  :class:`ChainPart` records ``kinematics`` and ``dynamics`` say which backend each part uses and why,
  and hold the model arrays (:class:`ChainArrays`) the kernels take.

The check against Pinocchio (the same configurations and tolerances as the callers had before):

* kinematics — the kernels' TCP pose, J and J̇ (:func:`~pitom.robot._kernels.tcp_kinematics`,
  :func:`~pitom.robot._kernels.tcp_jacobian_dot`) equal :meth:`Robot.fk`, :meth:`Robot.jacobian` and
  :meth:`Robot.jacobian_dot` to 1e-12 relative to each one's size (at least 1) at q = 0 and two random
  q (seed 2024, uniform in (−π, π)) with random q̇ (uniform in (−1, 1));
* dynamics — :func:`~pitom.robot._kernels.path_dynamics_point`'s m, b, d, e, g of (5.4) equal three
  Pinocchio RNEA passes plus the drive terms of (5.1) (:func:`pinocchio_path_dynamics`) to
  ``DYNAMICS_CHECK_TOL`` = 1e-10 relative at q = 0 and two random q (seed 504) with random f', f''.
  The dynamics part also needs a model without armature (:func:`~pitom.robot._kernels.supports`).

A model that does not qualify, or kernels that disagree, take Pinocchio under AUTO; the reason names
the joint, the armature or the configuration and the quantity that disagreed.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from enum import Enum
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import PitomError, RobotModelError
from . import _kernels

KINEMATICS_CHECK_TOL = 1e-12  # relative: the kernels' fk, J, J̇ against Pinocchio's (rounding is ~1e-15)
DYNAMICS_CHECK_TOL = 1e-10  # relative: the kernel's m, b, d, e, g against Pinocchio's


class KernelBackend(Enum):
    """How the chain's kinematics (5.3) and dynamics (5.4) are evaluated: ``AUTO`` picks COMPILED where
    the model qualifies and the kernels agree with Pinocchio (else PINOCCHIO); ``COMPILED`` the numba
    kernels of :mod:`pitom.robot._kernels` (an error where they cannot be used); ``PINOCCHIO`` the
    Pinocchio implementation (any joint type)."""

    AUTO = "auto"
    COMPILED = "compiled"
    PINOCCHIO = "pinocchio"

    @classmethod
    def resolve(cls, value, where: str, error: type[PitomError] = RobotModelError) -> "KernelBackend":
        """``value`` (a KernelBackend or its string value) as a KernelBackend, or ``error`` naming
        ``where`` and the allowed values."""
        try:
            return cls(value)
        except ValueError:
            names = ", ".join(repr(b.value) for b in cls)
            raise error(f"{where}: unknown kernel backend {value!r}; one of {names}") from None


class ChainArrays(NamedTuple):
    """The model data the kernels take: ``parent`` (n,) parent joint indices (−1 = base), ``geom`` the
    flat joint placements, body inertias and gravity of :func:`~pitom.robot._kernels.model_arrays`,
    ``frame`` (13,) the TCP frame of :func:`~pitom.robot._kernels.frame_array` and ``drive`` (4, n) the
    drive rows of :func:`~pitom.robot._kernels.drive_rows` (treat as read-only)."""

    parent: np.ndarray
    geom: np.ndarray
    frame: np.ndarray | None
    drive: np.ndarray


@dataclass(frozen=True)
class ChainPart:
    """Which backend one part of the chain (``"kinematics"`` or ``"dynamics"``) uses, and why.

    ``backend`` is COMPILED or PINOCCHIO (never AUTO); ``requested`` the choice it was resolved from;
    ``arrays`` the kernels' :class:`ChainArrays` when COMPILED, else None."""

    part: str
    backend: KernelBackend
    requested: KernelBackend
    reason: str
    arrays: ChainArrays | None

    @property
    def compiled(self) -> bool:
        return self.backend is KernelBackend.COMPILED


_PARTS = ("kinematics", "dynamics")


class CompiledChain:
    """The compiled chain of one robot (build with :func:`compiled_chain`): the kernels' model arrays and
    the backend of each part, checked against Pinocchio once (lazily, at the first request that needs
    the kernels) and kept.

    :meth:`select` resolves a request; :attr:`kinematics` and :attr:`dynamics` are the robot's own
    choice (:attr:`pitom.robot.Robot.kernel_backend`) resolved."""

    def __reduce__(self):  # (the weak reference does not pickle: the robot's own chain, looked up again)
        return compiled_chain, (self._robot(),)

    def __init__(self, robot):
        self._robot = weakref.ref(robot)  # not a strong reference: the cache is keyed weakly by the robot
        self.robot_name = getattr(robot, "name", type(robot).__name__)
        self.requested = KernelBackend.resolve(getattr(robot, "kernel_backend", KernelBackend.AUTO),
                                               f"robot {self.robot_name}")
        self._model, self._drive = robot.model, robot.drive
        self._arrays: ChainArrays | None = None
        self._checked: dict[str, tuple[bool, str]] = {}

    def current(self, robot) -> bool:
        """Whether this record still describes ``robot`` (the same model and drive objects)."""
        return robot.model is self._model and robot.drive is self._drive

    @property
    def kinematics(self) -> ChainPart:
        """The TCP kinematics of (5.3) under the robot's choice."""
        return self.select("kinematics")

    @property
    def dynamics(self) -> ChainPart:
        """The dynamics evaluation of (5.4) (and the elastic plant's model data) under the robot's choice."""
        return self.select("dynamics")

    def select(self, part: str, backend=None, *, error: type[PitomError] = RobotModelError) -> ChainPart:
        """The :class:`ChainPart` of ``part`` for the request ``backend`` (a :class:`KernelBackend` or its
        value; None or AUTO: the robot's choice). COMPILED where the kernels cannot be used raises
        ``error`` with the reason; a bad value raises ``error`` naming the allowed values."""
        if part not in _PARTS:
            raise RobotModelError(f"robot {self.robot_name}: unknown chain part {part!r}; one of {', '.join(_PARTS)}")
        req = KernelBackend.AUTO if backend is None else KernelBackend.resolve(backend, f"robot {self.robot_name} {part}",
                                                                              error)
        if req is KernelBackend.AUTO:
            req = self.requested
        if req is KernelBackend.PINOCCHIO:
            return ChainPart(part, KernelBackend.PINOCCHIO, req, "requested (backend 'pinocchio')", None)
        ok, why = self._check(part)
        if ok:
            return ChainPart(part, KernelBackend.COMPILED, req, why, self._arrays)
        if req is KernelBackend.COMPILED:
            raise error(f"robot {self.robot_name}: the compiled {part} kernels cannot be used: {why}; "
                        "use backend 'auto' or 'pinocchio'")
        return ChainPart(part, KernelBackend.PINOCCHIO, req, why, None)

    def __repr__(self) -> str:
        done = ", ".join(f"{p}: {'compiled' if self._checked[p][0] else 'pinocchio'}" for p in _PARTS if p in self._checked)
        return f"CompiledChain({self.robot_name!r}, requested={self.requested.value!r}{', ' + done if done else ''})"

    # ------------------------------------------------------------------ the check, once per part
    def _check(self, part: str) -> tuple[bool, str]:
        hit = self._checked.get(part)
        if hit is None:
            robot = self._robot()
            if robot is None:
                raise RobotModelError(f"robot {self.robot_name}: the robot of this compiled chain no longer exists")
            hit = self._checked[part] = (self._check_kinematics(robot) if part == "kinematics"
                                         else self._check_dynamics(robot))
        return hit

    def _get_arrays(self, model, tcp) -> ChainArrays:
        if self._arrays is None:
            parent, geom = _kernels.model_arrays(model)
            frame = _kernels.frame_array(model, tcp) if tcp is not None else None
            # writable (a read-only array would compile a second specialization of every kernel): never written
            self._arrays = ChainArrays(parent, geom, frame, _kernels.drive_rows(self._drive))
        return self._arrays

    def _check_kinematics(self, robot) -> tuple[bool, str]:
        model = robot.model
        why = _unsupported(model, dynamics=False)
        if why:
            return False, why
        tcp = _tcp_frame(model)
        if tcp is None:
            return False, "the model has no 'tcp' frame"
        arrays = self._get_arrays(model, tcp)
        n = robot.dof
        if arrays.parent.size != n or not 0 <= int(arrays.frame[0]) < n:
            return False, "the TCP frame is not on the chain"
        rng = np.random.default_rng(2024)
        checks = [(q, rng.uniform(-1.0, 1.0, n)) for q in (np.zeros(n), *rng.uniform(-np.pi, np.pi, (2, n)))]
        Ro, po, X, J, Jd = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((4, 4)), np.empty((6, n)), np.empty((6, n))
        for k, (q, dq) in enumerate(checks):
            _kernels.tcp_kinematics(arrays.parent, arrays.geom, arrays.frame, q, Ro, po, X, J)
            _kernels.tcp_jacobian_dot(arrays.parent, arrays.frame, Ro, po, X, dq, Jd)
            for name, got, want in (("the TCP pose", X, robot.fk(q)), ("J", J, robot.jacobian(q)),
                                    ("J̇", Jd, robot.jacobian_dot(q, dq))):
                err = float(np.abs(got - want).max()) / max(1.0, float(np.abs(want).max()))
                if not err <= KINEMATICS_CHECK_TOL:
                    return False, (f"the kernels' {name} differs from Pinocchio's at check configuration {k} by "
                                   f"{err:.2e} (relative; tolerance {KINEMATICS_CHECK_TOL:g})")
        return True, (f"revolute-z joints; fk, J and J̇ equal Pinocchio's to {KINEMATICS_CHECK_TOL:g} on "
                      f"{len(checks)} seeded configurations")

    def _check_dynamics(self, robot) -> tuple[bool, str]:
        model = robot.model
        why = _unsupported(model, dynamics=True)
        if why:
            return False, why
        arrays = self._get_arrays(model, _tcp_frame(model))
        n = robot.dof
        data = model.createData()
        rng = np.random.default_rng(504)
        names = ("m", "b", "d", "e", "g")
        for k, q in enumerate((np.zeros(n), *rng.uniform(-np.pi, np.pi, (2, n)))):
            dq, ddq = rng.uniform(-1.0, 1.0, (2, n))
            code, out = _kernels.path_dynamics_point(arrays.parent, arrays.geom, arrays.drive, q, dq, ddq)
            if code:
                return False, f"the dynamics kernel failed (code {code}) at check configuration {k}"
            want = pinocchio_path_dynamics(model, data, DriveTerms.of(self._drive), q, dq, ddq)
            for i, w in enumerate(want):
                err = float(np.abs(out[i] - w).max()) / max(1.0, float(np.abs(w).max()))
                if not err <= DYNAMICS_CHECK_TOL:
                    return False, (f"the dynamics kernel's {names[i]} of (5.4) differs from Pinocchio's at check "
                                   f"configuration {k} by {err:.2e} (relative; tolerance {DYNAMICS_CHECK_TOL:g})")
        return True, (f"revolute-z joints, no armature; m, b, d, e, g of (5.4) equal Pinocchio's RNEA to "
                      f"{DYNAMICS_CHECK_TOL:g} on 3 seeded configurations")


class DriveTerms(NamedTuple):
    """The drive's link-side terms of (5.1) used by (5.4), per joint: r²J_m, r²f_v, r·f_c for q̇_m > 0 and < 0."""

    reflected_inertia: np.ndarray
    viscous: np.ndarray
    coulomb_pos: np.ndarray
    coulomb_neg: np.ndarray

    @classmethod
    def of(cls, drive) -> "DriveTerms":
        r = np.asarray(drive.gear_ratio, dtype=float)
        return cls(np.asarray(drive.reflected_inertia, dtype=float), np.asarray(r**2 * drive.viscous, dtype=float),
                   r * np.asarray(drive.coulomb_pos, dtype=float), r * np.asarray(drive.coulomb_neg, dtype=float))

    def friction(self, dq):
        """(d, e_coulomb) of (5.4) for tangent(s) f': d = r²f_v f', e_c = r·f_c(sign f') (none where f'_i = 0; the
        motion's direction ṡ > 0, and r > 0, so sign(r f') = sign f')."""
        coul = np.where(dq > 0, self.coulomb_pos, np.where(dq < 0, self.coulomb_neg, 0.0))
        return self.viscous * dq, coul


def pinocchio_path_dynamics(model, data, terms: DriveTerms, q, dq, ddq):
    """(m, b, d, e, g) of (5.4) at one point by three Pinocchio RNEA passes plus the drive terms of (5.1):
    g = G(q), m = M_r f' + r²J_m f', b = M_r f'' + C(q, f')f' + r²J_m f'', d = r²f_v f',
    e = G + r·f_c(sign f') — the reference of the dynamics check, and the Pinocchio backend of
    :class:`pitom.planning.dynamics.DynamicsEvaluator`."""
    zero = np.zeros(model.nv)
    g = pin.rnea(model, data, q, zero, zero).copy()
    m = pin.rnea(model, data, q, zero, dq) - g + terms.reflected_inertia * dq
    b = pin.rnea(model, data, q, dq, ddq) - g + terms.reflected_inertia * ddq
    d, coul = terms.friction(dq)
    return m, b, d, g + coul, g


def _unsupported(model, dynamics: bool) -> str:
    """Why the kernels do not take the model ('' if they do): the first joint that is not revolute about
    its z axis, or (dynamics) the armature — the reasons behind :func:`pitom.robot._kernels.supports`."""
    if not _kernels.supports(model, dynamics=False):
        for i in range(1, model.njoints):
            kind = model.joints[i].shortname()
            if kind != "JointModelRZ":
                return (f"joint {i} ({model.names[i]}) is a {kind}; the kernels take joints revolute about their "
                        "own z axis only")
        return "a joint is not revolute about its own z axis"
    if dynamics and not _kernels.supports(model, dynamics=True):
        return ("the model has armature (Pinocchio adds it to M's diagonal; the dynamics kernels do not model it, "
                "pitom puts the motor inertia into the drive)")
    return ""


def _tcp_frame(model):
    """The id of the model's last frame named 'tcp' (the one :class:`pitom.robot.Robot` adds), or None."""
    ids = [i for i, f in enumerate(model.frames) if f.name == "tcp"]
    return ids[-1] if ids else None


_CHAINS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def compiled_chain(robot) -> CompiledChain:
    """The :class:`CompiledChain` of ``robot``: one per Robot object (and model and drive), kept while the
    robot lives; the check against Pinocchio runs at the first request of each part."""
    chain = _CHAINS.get(robot)
    if chain is None or not chain.current(robot):
        chain = _CHAINS[robot] = CompiledChain(robot)
    return chain
