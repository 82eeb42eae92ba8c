"""The immutable robot model: rigid-body dynamics (Pinocchio) + drives + limits + tool.

Implements the rigid model (5.1) used by the planner and the link-side terms of the elastic
model (3.1) used by the plant and the controllers:

* ``link_mass_matrix`` M_r(q) — link inertia only, (3.1a);
* ``mass_matrix`` M(q) = M_r(q) + r² J_m — with the reflected motor inertia, (3.3)/(5.1);
* ``coriolis`` C(q, q̇)q̇ (a vector), ``gravity`` G(q);
* ``inverse_dynamics`` τ = M(q)q̈ + C(q, q̇)q̇ + G(q) + r·f_m(r·q̇), (5.1);
* ``fk``, ``jacobian`` (6×n, base frame, rows [v; ω] of the TCP) and ``jacobian_dot``
  (its time derivative, needed for f'' of Cartesian paths (5.3)).

Arrays are SI and time-first: functions that take q of shape (dof,) also take (N, dof) and
return a leading N axis. The Pinocchio ``Model`` is never changed after construction; the
scratch ``Data`` belongs to this object, so one Robot must not be shared between threads
(use :meth:`copy`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import numpy as np
import pinocchio as pin

from ..errors import RobotModelError
from .chain import CompiledChain, KernelBackend, compiled_chain
from .drive import Drive, Limits

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_FLOAT64 = np.dtype(np.float64)


@dataclass(frozen=True)
class Provenance:
    """Where a robot's numbers come from: ``sources`` maps a field to its citation,
    ``assumptions`` maps a field to the reason for the value chosen where no source gives one."""

    sources: Mapping[str, str] = field(default_factory=dict)
    assumptions: Mapping[str, str] = field(default_factory=dict)
    file: str | None = None


class Robot:
    """A serial robot with elastic joints. Build with :func:`pitom.load_robot`."""

    def __init__(
        self,
        name: str,
        model: pin.Model,
        tcp_parent_joint: int,
        flange: pin.SE3,
        tool: pin.SE3,
        drive: Drive,
        limits: Limits,
        configurations: Mapping[str, np.ndarray] | None = None,
        description: str = "",
        provenance: Provenance | None = None,
        kernel_backend: KernelBackend | str = KernelBackend.AUTO,
    ):
        if model.nq != model.nv:
            raise RobotModelError(f"{name}: only joints with nq == nv are supported (got {model.nq}, {model.nv})")
        if drive.dof != model.nv or limits.q_min.size != model.nv:
            raise RobotModelError(
                f"{name}: model has {model.nv} joints but drive has {drive.dof} and limits {limits.q_min.size}"
            )
        self.name = name
        self.kernel_backend = KernelBackend.resolve(kernel_backend, f"{name}: Robot kernel_backend")
        self.description = description
        model = pin.Model(model)  # our own copy: the tcp frame is added to it below
        self._model = model
        self.drive = drive
        self._reflected = drive.reflected_inertia
        self.limits = limits
        self.provenance = provenance or Provenance()
        self._flange = flange
        self._tool = tool
        self._tcp_joint = tcp_parent_joint
        tcp = pin.Frame("tcp", tcp_parent_joint, flange * tool, pin.FrameType.OP_FRAME)
        self._tcp_frame = model.addFrame(tcp)
        self._data = model.createData()
        configs = {"zero": np.zeros(model.nv)}
        for key, value in (configurations or {}).items():
            arr = np.array(value, dtype=float)
            if arr.shape != (model.nv,):
                raise RobotModelError(f"{name}: configuration '{key}' has shape {arr.shape}, expected ({model.nv},)")
            arr.setflags(write=False)
            configs[key] = arr
        self.configurations = MappingProxyType(configs)
        nv = int(model.nv)
        self._row_shapes = ((nv,), (nv, nv), (6, nv))  # one row's value of _map's users: vector, matrix, Jacobian
        object.__setattr__(self, "_sealed", True)

    def __setattr__(self, key, value):
        """A Robot is immutable once built (its model, drive and limits are shared by every stage)."""
        if getattr(self, "_sealed", False):
            raise RobotModelError(
                f"{self.name}: Robot is immutable ('{key}' cannot be set); use copy() or perturbed() for a changed robot"
            )
        object.__setattr__(self, key, value)

    # ------------------------------------------------------------------ basics
    @property
    def dof(self) -> int:
        return int(self._model.nv)

    @property
    def model(self) -> pin.Model:
        """The Pinocchio model of the links (no motor inertia). Treat as read-only."""
        return self._model

    @property
    def tool(self) -> np.ndarray:
        """(4, 4) flange-to-TCP transform."""
        return self._tool.homogeneous.copy()

    @property
    def flange(self) -> np.ndarray:
        """(4, 4) placement of the flange in the frame of the last joint."""
        return self._flange.homogeneous.copy()

    def copy(self) -> "Robot":
        """An independent Robot (own scratch data) sharing no mutable state with this one."""
        model = pin.Model(self._model)  # already carries the tcp frame
        clone = Robot.__new__(Robot)
        clone.__dict__.update(self.__dict__)
        clone.__dict__.update(_model=model, _data=model.createData())
        return clone

    def __reduce__(self):
        """Pickle as :meth:`copy` builds a clone: the same fields, the configurations as a plain dict (a mappingproxy
        does not pickle), the Pinocchio model by its own pickling; the scratch data is made anew."""
        state = {k: v for k, v in self.__dict__.items() if k not in ("_data", "configurations", "_sealed")}
        return _unpickle_robot, (state, dict(self.configurations))

    @property
    def kernels(self) -> CompiledChain:
        """The robot's compiled chain (:func:`pitom.robot.chain.compiled_chain`): which backend its
        kinematics and dynamics use under :attr:`kernel_backend`, and why."""
        return compiled_chain(self)

    def with_kernel_backend(self, backend: KernelBackend | str) -> "Robot":
        """An independent Robot whose Cartesian paths, planner dynamics and elastic plant use ``backend``
        (:class:`pitom.robot.chain.KernelBackend` or its value: 'auto', 'compiled', 'pinocchio'; a bad value
        raises RobotModelError naming them). COMPILED is checked here: RobotModelError with the reason
        if the kernels cannot be used for both the kinematics and the dynamics."""
        backend = KernelBackend.resolve(backend, f"{self.name}: with_kernel_backend")
        clone = self.copy()
        clone.__dict__["kernel_backend"] = backend
        if backend is KernelBackend.COMPILED:
            chain = compiled_chain(clone)
            chain.kinematics, chain.dynamics  # noqa: B018  (raise now, not at the first use)
        return clone

    def with_drive(self, **changes) -> "Robot":
        """An independent Robot whose :class:`Drive` has the given fields replaced (e.g.
        ``damping=...`` [N·m·s/rad]); the new drive is validated as any other and as a robot file's is at load
        (the bounds of the loader's ``_BOUNDS``, a finite rigid model; RobotModelError naming the field), limits are
        unchanged."""
        from dataclasses import fields, replace

        known = {f.name for f in fields(self.drive)}
        bad = sorted(set(changes) - known)
        if bad:
            raise RobotModelError(f"{self.name}: with_drive() got unknown Drive fields {bad}; known: {sorted(known)}")
        drive = replace(self.drive, **changes)
        clone = self.copy()
        clone.__dict__.update(drive=drive, _reflected=drive.reflected_inertia)
        from .loader import check_changed_robot  # (the loader imports this module)

        check_changed_robot(clone, f"{self.name}: with_drive({', '.join(sorted(changes))})")  # a file's bounds (trial 3 F14)
        return clone

    def perturbed(self, *, inertia_scale: float = 1.0, stiffness_scale: float = 1.0,
                  name: str | None = None) -> "Robot":
        """An independent Robot whose link masses and rotational inertias (every Pinocchio body
        inertia, centres of mass unchanged) are scaled by ``inertia_scale`` and joint stiffnesses k
        by ``stiffness_scale`` — the model a controller believes under Section 6.4's uncertainty.
        M_r(q), C(q, q̇)q̇ and G(q) scale by ``inertia_scale``; kinematics, motors, friction and
        limits are unchanged. The provenance is kept, with the perturbation recorded under
        ``assumptions["perturbed"]``. Default name: ``<name>-perturbed``. The result passes the load-time checks
        of a robot file (masses, inertias and stiffness inside the loader's bounds, a finite rigid model, a definite
        M_r) or is a RobotModelError naming the value."""
        for what, val in (("inertia_scale", inertia_scale), ("stiffness_scale", stiffness_scale)):
            if not (isinstance(val, (int, float)) and np.isfinite(val) and val > 0):
                raise RobotModelError(f"{self.name}: perturbed() needs a finite {what} > 0, got {val!r}")
        clone = self.copy()
        model = clone._model
        for i in range(1, model.njoints):
            inertia = model.inertias[i]
            model.inertias[i] = pin.Inertia(inertia.mass * inertia_scale, inertia.lever.copy(),
                                            inertia.inertia * inertia_scale)
        from dataclasses import replace

        drive = replace(self.drive, stiffness=self.drive.stiffness * stiffness_scale)
        clone.__dict__.update(_data=model.createData(), drive=drive, _reflected=drive.reflected_inertia,
                              name=name or f"{self.name}-perturbed")
        note = f"{self.name} with link inertias x{inertia_scale:g} and joint stiffness x{stiffness_scale:g}"
        previous = self.provenance.assumptions.get("perturbed")
        assumptions = dict(self.provenance.assumptions)
        assumptions["perturbed"] = f"{previous}; then {note}" if previous else note
        clone.__dict__["provenance"] = Provenance(sources=dict(self.provenance.sources), assumptions=assumptions,
                                                  file=self.provenance.file)
        from .loader import check_changed_robot  # (the loader imports this module)

        check_changed_robot(clone, f"{self.name}: perturbed(inertia_scale={inertia_scale:g}, "
                                   f"stiffness_scale={stiffness_scale:g})")  # a file's bounds (trial 3 F14)
        return clone

    def configuration(self, name: str) -> np.ndarray:
        try:
            return self.configurations[name]
        except KeyError:
            raise RobotModelError(
                f"{self.name}: no configuration '{name}'; known: {', '.join(self.configurations)}"
            ) from None

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, dof={self.dof})"

    # ------------------------------------------------------------------ checks
    def _vec(self, x, what: str) -> np.ndarray:
        """x as a float array of shape (dof,) or (N, dof) (N >= 0) of finite real numbers; RobotModelError naming
        ``what`` for another shape, a complex, boolean, string or object array, or a non-finite entry."""
        try:
            arr = np.asarray(x)
        except (TypeError, ValueError, OverflowError):
            raise RobotModelError(f"{self.name}: {what} must be an array of real numbers, got a {type(x).__name__} "
                                  "that is not a regular array") from None
        if arr.dtype is not _FLOAT64:  # the servo-rate callers pass float64: one identity test on their path
            if arr.dtype.kind not in "iuf":
                raise RobotModelError(
                    f"{self.name}: {what} must be an array of real numbers, got dtype {arr.dtype}"
                    + (" (complex: the imaginary part would be dropped)" if arr.dtype.kind == "c" else "")
                )
            arr = arr.astype(float)
        if arr.shape[-1:] != self._row_shapes[0] or arr.ndim > 2:
            raise RobotModelError(f"{self.name}: {what} must have shape ({self.dof},) or (N, {self.dof}), got {arr.shape}")
        if not np.isfinite(arr).all():
            raise RobotModelError(f"{self.name}: {what} has non-finite entries")
        return arr

    def _map(self, fn, arrays, names, shape):
        """fn(*arrays) for inputs of shape (dof,); row by row, stacked along a leading axis, for time-first
        (N, dof) inputs, which must all be time-first and of one length N (RobotModelError naming ``names``
        otherwise); N = 0 gives an empty (0,) + ``shape`` result (the shape of one row's value)."""
        first = arrays[0]
        for a, name in zip(arrays[1:], names[1:]):
            if a.shape != first.shape:
                raise RobotModelError(
                    f"{self.name}: {names[0]} has shape {first.shape} but {name} has {a.shape}; pass all as ({self.dof},) "
                    f"or all time-first with one length N, (N, {self.dof})"
                )
        if first.ndim == 1:
            return fn(*arrays)
        n = first.shape[0]
        if n == 0:
            return np.empty((0,) + shape)
        return np.stack([fn(*(a[i] for a in arrays)) for i in range(n)])

    # ------------------------------------------------------------------ rigid dynamics (5.1)
    def link_torque(self, q, qd, qdd) -> np.ndarray:
        """τ_r = M_r(q)q̈ + C(q, q̇)q̇ + G(q) [N·m]: link-only inverse dynamics (3.5), no motors."""
        q, qd, qdd = self._vec(q, "q"), self._vec(qd, "qd"), self._vec(qdd, "qdd")
        return self._map(lambda a, b, c: pin.rnea(self._model, self._data, a, b, c).copy(), (q, qd, qdd),
                         ("q", "qd", "qdd"), self._row_shapes[0])

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """τ = M(q)q̈ + C(q, q̇)q̇ + G(q) + r·f_m(r·q̇) [N·m], the rigid model (5.1), M = M_r + r²J_m."""
        q, qd, qdd = self._vec(q, "q"), self._vec(qd, "qd"), self._vec(qdd, "qdd")
        if q.ndim == 1 and qd.ndim == 1 and qdd.ndim == 1:  # the servo-rate path: no per-row dispatch
            tau = pin.rnea(self._model, self._data, q, qd, qdd) + self._reflected * qdd
        else:
            tau = self.link_torque(q, qd, qdd) + self._reflected * qdd
        return tau + self.drive.link_friction(qd)

    def link_mass_matrix(self, q) -> np.ndarray:
        """M_r(q) [kg·m²], the link inertia of (3.1a), shape (dof, dof) or (N, dof, dof)."""
        q = self._vec(q, "q")

        def one(x):
            m = pin.crba(self._model, self._data, x)
            return np.triu(m) + np.triu(m, 1).T

        return self._map(one, (q,), ("q",), self._row_shapes[1])

    def mass_matrix(self, q) -> np.ndarray:
        """M(q) = M_r(q) + r²J_m [kg·m²], the rigid-model inertia of (3.3)/(5.1)."""
        return self.link_mass_matrix(q) + np.diag(self.drive.reflected_inertia)

    def gravity(self, q) -> np.ndarray:
        """G(q) [N·m]."""
        q = self._vec(q, "q")
        return self._map(lambda x: pin.computeGeneralizedGravity(self._model, self._data, x).copy(), (q,), ("q",),
                         self._row_shapes[0])

    def coriolis(self, q, qd) -> np.ndarray:
        """The vector C(q, q̇)q̇ [N·m] (Coriolis and centrifugal torques)."""
        q, qd = self._vec(q, "q"), self._vec(qd, "qd")
        zero = np.zeros(self.dof)
        return self._map(
            lambda a, b: pin.rnea(self._model, self._data, a, b, zero) - pin.computeGeneralizedGravity(self._model, self._data, a),
            (q, qd),
            ("q", "qd"),
            self._row_shapes[0],
        )

    def link_forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """q̈ = M_r(q)⁻¹(τ − C(q, q̇)q̇ − G(q)) [rad/s²] by the articulated-body algorithm (links only);
        inputs (dof,) or time-first (N, dof)."""
        q, qd, tau = self._vec(q, "q"), self._vec(qd, "qd"), self._vec(tau, "tau")
        return self._map(lambda a, b, c: pin.aba(self._model, self._data, a, b, c).copy(), (q, qd, tau),
                         ("q", "qd", "tau"), self._row_shapes[0])

    def potential_energy(self, q):
        """Gravitational potential energy of the links [J] (zero at the base origin): a float for q (dof,),
        (N,) for time-first q (N, dof)."""
        q = self._vec(q, "q")
        if q.ndim == 1:
            return float(pin.computePotentialEnergy(self._model, self._data, q))
        return np.array([pin.computePotentialEnergy(self._model, self._data, x) for x in q])

    # ------------------------------------------------------------------ kinematics
    def fk(self, q) -> np.ndarray:
        """TCP pose in the base frame, (4, 4) or (N, 4, 4)."""
        q = self._vec(q, "q")

        def one(x):
            pin.forwardKinematics(self._model, self._data, x)
            return pin.updateFramePlacement(self._model, self._data, self._tcp_frame).homogeneous.copy()

        return self._map(one, (q,), ("q",), (4, 4))

    def jacobian(self, q) -> np.ndarray:
        """TCP Jacobian in the base frame, rows [v; ω], shape (6, dof) or (N, 6, dof).

        v is the velocity of the TCP point and ω the angular velocity, both in base coordinates.
        """
        q = self._vec(q, "q")
        return self._map(
            lambda x: pin.computeFrameJacobian(self._model, self._data, x, self._tcp_frame, _LWA).copy(), (q,), ("q",),
            self._row_shapes[2],
        )

    def ik(self, X, q_near) -> np.ndarray:
        """Joint configuration [rad] reaching the TCP pose X ((4, 4), base frame) on the branch
        closest to ``q_near``; see :func:`pitom.robot.ik.ik` (analytic OPW / planar, else DLS)."""
        from .ik import ik

        return ik(self, X, q_near)

    def jacobian_dot(self, q, qd) -> np.ndarray:
        """dJ/dt of :meth:`jacobian` along (q, q̇) [(6, dof)], so that ẍ = J q̈ + J̇ q̇."""
        q, qd = self._vec(q, "q"), self._vec(qd, "qd")

        def one(a, b):
            pin.computeJointJacobiansTimeVariation(self._model, self._data, a, b)
            pin.updateFramePlacements(self._model, self._data)
            return pin.getFrameJacobianTimeVariation(self._model, self._data, self._tcp_frame, _LWA).copy()

        return self._map(one, (q, qd), ("q", "qd"), self._row_shapes[2])


def _unpickle_robot(state, configurations):
    """A Robot from :meth:`Robot.__reduce__`'s fields (immutable again; own scratch data)."""
    robot = Robot.__new__(Robot)
    robot.__dict__.update(state)
    robot.__dict__.update(_data=state["_model"].createData(), configurations=MappingProxyType(configurations))
    nv = int(state["_model"].nv)  # (a Robot pickled before _row_shapes existed)
    robot.__dict__.setdefault("_row_shapes", ((nv,), (nv, nv), (6, nv)))
    object.__setattr__(robot, "_sealed", True)
    return robot
