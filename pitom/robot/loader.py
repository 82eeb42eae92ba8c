"""Robot files: TOML holding a DH table (or naming a URDF) plus drives, limits and provenance.

Schema (all per-joint fields are arrays of length dof; SI units: m, kg, kg·m², rad, s, N·m)::

    [robot]        name, description, gravity = [gx, gy, gz] (base frame, m/s²)
    [kinematics]   type = "dh" with d, a, alpha, offset   (standard DH, see pitom.robot.dh)
                   or type = "urdf" with file = "x.urdf" (relative to the TOML), tcp_frame = "tool0",
                      joints = [names]  (optional: the URDF's actuated joints, in order)
    [links]        (dh only) mass, com = [[x, y, z], ...], inertia = [[ixx, iyy, izz, ixy, ixz, iyz], ...]
    [drive]        gear_ratio, motor_inertia, stiffness, damping, viscous, coulomb_pos, coulomb_neg,
                   motor_torque_max, motor_speed_max
    [limits]       q_min, q_max, and optionally qd_max, tau_max (default: motor limits through r)
    [tool]         xyz, rpy (flange → TCP)
    [configurations]  name = [q1, ..., qn]
    [provenance.sources]      field = "citation"
    [provenance.assumptions]  field = "why this value"
"""

from __future__ import annotations

import difflib
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import RobotFileError, RobotModelError
from .dh import build_dh_model
from .drive import Drive, Limits
from .model import Provenance, Robot

LIBRARY = Path(__file__).with_name("library")

_DRIVE_FIELDS = (
    "gear_ratio",
    "motor_inertia",
    "stiffness",
    "damping",
    "viscous",
    "coulomb_pos",
    "coulomb_neg",
    "motor_torque_max",
    "motor_speed_max",
)


# every key a robot file may hold, per section ("*": free-form tables of names); anything else is a typo
_SCHEMA = {
    "robot": ("name", "description", "gravity"),
    "kinematics": ("type", "d", "a", "alpha", "offset", "file", "tcp_frame", "joints"),
    "links": ("mass", "com", "inertia"),
    "drive": _DRIVE_FIELDS,
    "limits": ("q_min", "q_max", "qd_max", "tau_max"),
    "tool": ("xyz", "rpy"),
    "configurations": "*",
    "provenance": ("sources", "assumptions"),
}
_KIND_KEYS = {"dh": ("d", "a", "alpha", "offset"), "urdf": ("file", "tcp_frame", "joints")}


def _unknown(key: str, known, where: str, path: Path) -> RobotFileError:
    hint = difflib.get_close_matches(key, list(known), n=1)
    also = f"; did you mean '{hint[0]}'?" if hint else f"; known: {', '.join(known)}"
    return RobotFileError(f"{path}: unknown {where} '{key}'{also}")


def _check_schema(doc: dict, path: Path) -> None:
    """Refuse unknown sections and keys (a misspelt field would otherwise load with its default)."""
    for section, table in doc.items():
        if section not in _SCHEMA:
            raise _unknown(section, _SCHEMA, "section", path)
        if not isinstance(table, dict):
            raise RobotFileError(f"{path}: [{section}] must be a table")
        keys = _SCHEMA[section]
        if keys == "*":
            continue
        for key in table:
            if key not in keys:
                raise _unknown(key, keys, f"key in [{section}]", path)
    kin = doc.get("kinematics", {})
    kind = kin.get("type")
    if kind in _KIND_KEYS:
        other = [k for k in kin if k != "type" and k not in _KIND_KEYS[kind]]
        if other:
            raise RobotFileError(f"{path}: [kinematics] type = '{kind}' does not use {', '.join(other)}")
    drive = doc.get("drive", {})
    if ("coulomb_pos" in drive) != ("coulomb_neg" in drive):
        given, missing = ("coulomb_pos", "coulomb_neg") if "coulomb_pos" in drive else ("coulomb_neg", "coulomb_pos")
        raise RobotFileError(f"{path}: [drive] gives {given} but not {missing}; give both (motor side, N·m)")


def bundled_robots() -> list[str]:
    """Names of the robots shipped with pitom."""
    return sorted(p.stem for p in LIBRARY.glob("*.toml"))


def _resolve(name_or_path) -> Path:
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if p.is_dir():
            raise RobotFileError(f"robot file {p} is a folder, not a TOML file")
        if not p.is_file():
            raise RobotFileError(f"robot file {p} does not exist")
        return p
    candidate = LIBRARY / f"{name_or_path}.toml"
    if not candidate.is_file():
        raise RobotFileError(
            f"unknown robot '{name_or_path}': not a file and not bundled (bundled: {', '.join(bundled_robots())})"
        )
    return candidate


def _get(table: dict, key: str, where: str, path: Path):
    if key not in table:
        raise RobotFileError(f"{path}: [{where}] is missing '{key}'")
    return table[key]


def _array(table, key, where, path, n=None, default=None, width=()) -> np.ndarray:
    """table[key] as a finite float array of shape (n,) + width (width None: any trailing shape)."""
    if key not in table and default is not None:
        value = default
    else:
        value = _get(table, key, where, path)
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RobotFileError(f"{path}: [{where}] {key} is not numeric: {exc}") from None
    if n is not None and arr.shape[:1] != (n,):
        raise RobotFileError(f"{path}: [{where}] {key} has {arr.shape[:1] or 'no'} entries, expected {n}")
    if width is not None and n is not None and arr.shape[1:] != width:
        shape = (n,) + width if n is not None else width
        raise RobotFileError(f"{path}: [{where}] {key} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise RobotFileError(f"{path}: [{where}] {key} has non-finite entries")
    return arr


def load_robot(name_or_path) -> Robot:
    """Load a bundled robot by name ("planar2", "puma560", "heavy6") or a robot TOML file by path."""
    path = _resolve(name_or_path)
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise RobotFileError(f"{path}: not valid TOML: {exc}") from None
    _check_schema(doc, path)
    for section in ("robot", "kinematics", "drive", "limits"):
        if section not in doc:
            raise RobotFileError(f"{path}: missing section [{section}]")
    meta, kin = doc["robot"], doc["kinematics"]
    name = str(meta.get("name", path.stem))
    gravity = _array(meta, "gravity", "robot", path, 3, default=[0.0, 0.0, -9.81])
    kind = _get(kin, "type", "kinematics", path)
    if kind == "dh":
        d = _array(kin, "d", "kinematics", path)
        if d.ndim != 1 or d.size == 0:
            raise RobotFileError(f"{path}: [kinematics] d must be a list of one number per joint, got shape {d.shape}")
        n = d.size
        links = doc.get("links")
        if links is None:
            raise RobotFileError(f"{path}: DH kinematics need a [links] section")
        limits_tab = doc["limits"]
        mass = _array(links, "mass", "links", path, n)
        inertia = _array(links, "inertia", "links", path, n, width=(6,))
        for j in range(n):  # m >= 0 and a positive semi-definite rotational inertia (the toolbox's PUMA link 1
            # carries only the moment about its axis, so the triangle inequality is not asked)
            ixx, iyy, izz, ixy, ixz, iyz = inertia[j]
            eig = np.linalg.eigvalsh(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
            tol = 1e-12 * max(1.0, float(np.abs(eig).max()))
            if mass[j] < 0 or eig[0] < -tol:
                raise RobotFileError(
                    f"{path}: [links] joint {j + 1}: mass {mass[j]} kg and inertia {inertia[j].tolist()} kg·m² are "
                    "not a rigid body (need m >= 0 and principal moments >= 0)"
                )
        try:
            model, flange = build_dh_model(
                name,
                d,
                _array(kin, "a", "kinematics", path, n),
                _array(kin, "alpha", "kinematics", path, n),
                _array(kin, "offset", "kinematics", path, n, default=np.zeros(n)),
                mass,
                _array(links, "com", "links", path, n, width=(3,)),
                inertia,
                gravity,
                q_min=_array(limits_tab, "q_min", "limits", path, n),
                q_max=_array(limits_tab, "q_max", "limits", path, n),
            )
        except (RuntimeError, ValueError) as exc:  # Pinocchio's own checks raise untyped errors
            raise RobotFileError(f"{path}: the DH model could not be built: {exc}") from None
        tcp_joint = n
    elif kind == "urdf":
        urdf = path.parent / str(_get(kin, "file", "kinematics", path))
        if not urdf.is_file():
            raise RobotFileError(f"{path}: URDF file {urdf} not found")
        try:
            model = pin.buildModelFromUrdf(str(urdf))
        except Exception as exc:  # Pinocchio raises plain exceptions on parse errors
            raise RobotFileError(f"{path}: Pinocchio could not parse {urdf}: {exc}") from None
        joints = kin.get("joints")
        if joints is not None:
            names = [model.names[i] for i in range(1, model.njoints)]
            if list(joints) != names:
                raise RobotFileError(f"{path}: URDF joints are {names}, the file expects {list(joints)}")
        model.gravity = pin.Motion(gravity, np.zeros(3))
        n = model.nv
        frame_name = str(_get(kin, "tcp_frame", "kinematics", path))
        if not model.existFrame(frame_name):
            raise RobotFileError(f"{path}: URDF has no frame '{frame_name}'")
        frame = model.frames[model.getFrameId(frame_name)]
        tcp_joint, flange = frame.parentJoint, frame.placement
    else:
        raise RobotFileError(f"{path}: [kinematics] type must be 'dh' or 'urdf', got {kind!r}")

    dtab = doc["drive"]
    drive_kwargs = {}
    for key in _DRIVE_FIELDS:
        default = np.zeros(n) if key in ("damping", "viscous", "coulomb_pos", "coulomb_neg") else None
        drive_kwargs[key] = _array(dtab, key, "drive", path, n, default=default)
    ltab = doc["limits"]
    tool_tab = doc.get("tool", {})
    tool = pin.SE3(
        pin.rpy.rpyToMatrix(*_array(tool_tab, "rpy", "tool", path, 3, default=[0.0, 0.0, 0.0])),
        _array(tool_tab, "xyz", "tool", path, 3, default=[0.0, 0.0, 0.0]),
    )
    prov = doc.get("provenance", {})
    for lim, motor in (("qd_max", drive_kwargs["motor_speed_max"] / drive_kwargs["gear_ratio"]),
                       ("tau_max", drive_kwargs["gear_ratio"] * drive_kwargs["motor_torque_max"])):
        if lim in ltab:
            given = _array(ltab, lim, "limits", path, n)
            over = np.flatnonzero(given > motor * (1 + 1e-9))
            if over.size:
                j = int(over[0])
                raise RobotFileError(
                    f"{path}: [limits] {lim} of joint {j + 1} is {given[j]:.6g}, above what its motor delivers through "
                    f"the gear ({motor[j]:.6g}: motor limit and gear_ratio of [drive])"
                )
    q_lo, q_hi = _array(ltab, "q_min", "limits", path, n), _array(ltab, "q_max", "limits", path, n)
    crossed = np.flatnonzero(q_lo >= q_hi)
    if crossed.size:
        j = int(crossed[0])
        raise RobotFileError(f"{path}: [limits] joint {j + 1}: q_min ({q_lo[j]}) must be below q_max ({q_hi[j]})")
    configurations = {}
    for cname, value in doc.get("configurations", {}).items():
        q = _array(doc["configurations"], cname, "configurations", path, n)
        out = np.flatnonzero((q < q_lo - 1e-9) | (q > q_hi + 1e-9))
        if out.size:
            j = int(out[0])
            raise RobotFileError(
                f"{path}: [configurations] {cname}: joint {j + 1} at {q[j]:.6g} rad is outside [{q_lo[j]:.6g}, {q_hi[j]:.6g}]"
            )
        configurations[cname] = q
    try:
        drive = Drive(**drive_kwargs)
        limits = Limits.from_drive(
            drive,
            _array(ltab, "q_min", "limits", path, n),
            _array(ltab, "q_max", "limits", path, n),
            qd_max=_array(ltab, "qd_max", "limits", path, n) if "qd_max" in ltab else None,
            tau_max=_array(ltab, "tau_max", "limits", path, n) if "tau_max" in ltab else None,
        )
        return Robot(
            name=name,
            model=model,
            tcp_parent_joint=tcp_joint,
            flange=flange,
            tool=tool,
            drive=drive,
            limits=limits,
            configurations=configurations,
            description=str(meta.get("description", "")),
            provenance=Provenance(
                sources=dict(prov.get("sources", {})),
                assumptions=dict(prov.get("assumptions", {})),
                file=str(path),
            ),
        )
    except RobotModelError as exc:
        raise RobotFileError(f"{path}: {exc}") from None
