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


def bundled_robots() -> list[str]:
    """Names of the robots shipped with pitom."""
    return sorted(p.stem for p in LIBRARY.glob("*.toml"))


def _resolve(name_or_path) -> Path:
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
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


def _array(table, key, where, path, n=None, default=None) -> np.ndarray:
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
    for section in ("robot", "kinematics", "drive", "limits"):
        if section not in doc:
            raise RobotFileError(f"{path}: missing section [{section}]")
    meta, kin = doc["robot"], doc["kinematics"]
    name = str(meta.get("name", path.stem))
    gravity = _array(meta, "gravity", "robot", path, default=[0.0, 0.0, -9.81])
    if gravity.shape != (3,):
        raise RobotFileError(f"{path}: [robot] gravity must have 3 entries")
    kind = _get(kin, "type", "kinematics", path)
    if kind == "dh":
        d = _array(kin, "d", "kinematics", path)
        n = d.size
        links = doc.get("links")
        if links is None:
            raise RobotFileError(f"{path}: DH kinematics need a [links] section")
        limits_tab = doc["limits"]
        model, flange = build_dh_model(
            name,
            d,
            _array(kin, "a", "kinematics", path, n),
            _array(kin, "alpha", "kinematics", path, n),
            _array(kin, "offset", "kinematics", path, n, default=np.zeros(n)),
            _array(links, "mass", "links", path, n),
            _array(links, "com", "links", path, n),
            _array(links, "inertia", "links", path, n),
            gravity,
            q_min=_array(limits_tab, "q_min", "limits", path, n),
            q_max=_array(limits_tab, "q_max", "limits", path, n),
        )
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
            configurations=doc.get("configurations", {}),
            description=str(meta.get("description", "")),
            provenance=Provenance(
                sources=dict(prov.get("sources", {})),
                assumptions=dict(prov.get("assumptions", {})),
                file=str(path),
            ),
        )
    except RobotModelError as exc:
        raise RobotFileError(f"{path}: {exc}") from None
