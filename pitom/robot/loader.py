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
import math
import os
import re
import sys
import tempfile
import tomllib
import xml.etree.ElementTree as ET
from contextlib import contextmanager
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

# Physically sensible magnitudes of every number of a robot file: (where.key, largest |value|, smallest
# value of a quantity that must be > 0 (None: may be 0 or negative), unit). Far beyond any industrial
# robot (a 1 km link, a 1000 t link, 1e5:1 gears), yet small enough that the products the dynamics
# form (M_r ~ m·L², r²·J_m, r·τ_m, k/J_m, ...) stay many decades below the float range; a value
# outside them is a typo or a unit error, rejected at load naming the key.
_POSITION_MAX = 1e3  # m or rad: lengths, angles, joint limits, configurations, the tool
_BOUNDS = {
    "robot.gravity": (1e3, None, "m/s²"),
    "kinematics.d": (_POSITION_MAX, None, "m"),
    "kinematics.a": (_POSITION_MAX, None, "m"),
    "kinematics.alpha": (_POSITION_MAX, None, "rad"),
    "kinematics.offset": (_POSITION_MAX, None, "rad"),
    "links.mass": (1e6, None, "kg"),
    "links.com": (_POSITION_MAX, None, "m"),
    "links.inertia": (1e12, None, "kg·m²"),
    "drive.gear_ratio": (1e5, 1e-3, ""),
    "drive.motor_inertia": (1e3, 1e-12, "kg·m²"),
    "drive.stiffness": (1e12, 1e-6, "N·m/rad"),
    "drive.damping": (1e12, None, "N·m·s/rad"),
    "drive.viscous": (1e6, None, "N·m·s/rad"),
    "drive.coulomb_pos": (1e6, None, "N·m"),
    "drive.coulomb_neg": (1e6, None, "N·m"),
    "drive.motor_torque_max": (1e6, 1e-9, "N·m"),
    "drive.motor_speed_max": (1e6, 1e-9, "rad/s"),
    "limits.q_min": (_POSITION_MAX, None, "rad or m"),
    "limits.q_max": (_POSITION_MAX, None, "rad or m"),
    "limits.qd_max": (1e11, None, "rad/s or m/s"),
    "limits.tau_max": (1e11, None, "N·m or N"),
    "tool.xyz": (_POSITION_MAX, None, "m"),
    "tool.rpy": (_POSITION_MAX, None, "rad"),
    "configurations": (_POSITION_MAX, None, "rad or m"),
}



def _not_a_rigid_body(mass, ixx, iyy, izz, ixy, ixz, iyz):
    """None for a rigid body's mass and rotational inertia (m >= 0, principal moments >= 0 to 1e-12 of the largest;
    the triangle inequality is not asked: the toolbox's PUMA link 1 carries only the moment about its axis), else the
    principal moments (ascending), for the message."""
    eig = np.linalg.eigvalsh(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
    tol = 1e-12 * max(1.0, float(np.abs(eig).max()))
    return eig if (mass < 0 or eig[0] < -tol) else None


@contextmanager
def _stderr_fd_captured():
    """The process's file descriptor 2 into a temporary file for the duration (urdfdom, inside Pinocchio, logs its
    parse errors from C++ straight to fd 2: lines naming its own source file before pitom's one-line error); yields
    the file, read after the block."""
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no fd 2 to redirect (an embedding without one): leave it alone
        yield None
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield tmp
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def _urdfdom_log(tmp) -> list[str]:
    """The non-blank lines urdfdom logged into ``tmp`` (none if nothing was captured)."""
    if tmp is None:
        return []
    tmp.seek(0)
    return [line.strip() for line in tmp.read().decode("utf-8", "replace").splitlines() if line.strip()]


def _urdfdom_says(lines) -> str:
    """The first line of urdfdom's log that says what is wrong (e.g. "Error=XML_ERROR_PARSING_ELEMENT ... Line
    number=1"), without its "at line … in /project/urdfdom/…" source location; "" if it logged nothing."""
    for line in lines:
        if not line.startswith("at line "):
            return line.removeprefix("Error:").strip()
    return ""


def urdf_model(urdf, where: str = ""):
    """The Pinocchio model of the URDF file ``urdf``; RobotFileError (prefixed by ``where``) if the file is
    missing or Pinocchio cannot parse it (naming what urdfdom logged, which is kept off the terminal)."""
    urdf = Path(urdf)
    if not urdf.is_file():
        raise RobotFileError(f"{where}URDF file {urdf} not found")
    with _stderr_fd_captured() as log:
        try:
            model = pin.buildModelFromUrdf(str(urdf))
            failure = None
        except Exception as exc:  # Pinocchio raises plain exceptions on parse errors
            failure = exc
        lines = _urdfdom_log(log)
    said = _urdfdom_says(lines)
    if failure is not None:
        said = f" (urdfdom: {said})" if said else ""
        raise RobotFileError(f"{where}Pinocchio could not parse {urdf}: {failure}{said}") from None
    _check_urdf_inertials(urdf, where)
    errors = [line.removeprefix("Error:").strip() for line in lines if line.startswith("Error:")]
    if errors:  # urdfdom logs some errors and parses on: an <inertial> it cannot read becomes a massless link
        said = errors[0]
        raise RobotFileError(f"{where}URDF {urdf}: urdfdom reported \"{said}\" and would go on with that part "
                             "zeroed (an unreadable <inertial> loads as a massless link); fix the URDF")
    return model


# a decimal number as urdfdom reads one (no surrounding blanks, no "nan"/"inf": urdfdom refuses those and zeroes the link)
_URDF_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def _urdf_numbers(element, attr: str, count: int, what: str, default: str | None = None) -> np.ndarray:
    """The ``count`` finite numbers of attribute ``attr`` of the URDF element (blank-separated), RobotFileError
    (``what`` names the link and the tag) if missing, not decimal numbers, or not finite."""
    text = element.get(attr, default) if element is not None else default
    if text is None:
        raise RobotFileError(f"{what} has no {attr}=\"...\" (urdfdom would load the link as massless)")
    parts = text.split() if count > 1 else [text]
    if len(parts) != count or not all(_URDF_NUMBER.fullmatch(t) for t in parts):
        raise RobotFileError(f"{what}: {attr}=\"{text:.60}\" is not "
                             f"{'a finite decimal number' if count == 1 else f'{count} finite decimal numbers'} "
                             "(urdfdom would load the link as massless)")
    values = np.array([float(t) for t in parts])
    if not np.all(np.isfinite(values)):
        raise RobotFileError(f"{what}: {attr}=\"{text:.60}\" is not finite")
    return values


def _check_urdf_inertials(urdf: Path, where: str) -> None:
    """RobotFileError naming the link and the value unless every <link>'s <inertial> of the URDF is a rigid body
    as the DH branch asks of [links]: mass m >= 0 and a positive semi-definite rotational inertia (the triangle
    inequality is not asked, as there), every number a finite decimal (the magnitudes of _BOUNDS are not asked of a
    URDF: _check_dynamics_finite catches those that overflow the dynamics). Read from the
    XML itself: urdfdom loads an unreadable value ("nan", "inf", blanks) as a zero mass and inertia after a log
    line only, and Pinocchio takes a negative mass or an indefinite inertia as given."""
    try:
        root = ET.parse(urdf).getroot()
    except (ET.ParseError, OSError) as exc:
        raise RobotFileError(f"{where}URDF {urdf} cannot be read as XML: {exc}") from None
    shown = f"{where}URDF {urdf}"

    def child(element, tag):  # the first child of that local name (urdfdom ignores an XML namespace; so do we)
        return next((c for c in element if isinstance(c.tag, str) and c.tag.rsplit("}", 1)[-1] == tag), None)

    for link in root:
        if not (isinstance(link.tag, str) and link.tag.rsplit("}", 1)[-1] == "link"):
            continue
        inertial = child(link, "inertial")
        if inertial is None:  # no <inertial>: a massless link by the URDF's definition (a frame)
            continue
        name = link.get("name", "?")
        at = f"{shown}: link '{name}'"
        mass_el, inertia_el = child(inertial, "mass"), child(inertial, "inertia")
        if mass_el is None or inertia_el is None:
            raise RobotFileError(f"{at}: <inertial> needs <mass value=...> and <inertia ixx=... izz=...> "
                                 "(urdfdom would load the link as massless)")
        mass = float(_urdf_numbers(mass_el, "value", 1, f"{at} <mass>")[0])
        ixx, ixy, ixz, iyy, iyz, izz = (float(_urdf_numbers(inertia_el, k, 1, f"{at} <inertia>")[0])
                                        for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
        origin = child(inertial, "origin")
        for attr in ("xyz", "rpy"):
            _urdf_numbers(origin, attr, 3, f"{at} <inertial><origin>", default="0 0 0")
        eig = _not_a_rigid_body(mass, ixx, iyy, izz, ixy, ixz, iyz)
        if eig is not None:
            raise RobotFileError(
                f"{at}: mass {mass:.6g} kg and inertia (ixx, ixy, ixz, iyy, iyz, izz) = "
                f"({ixx:.6g}, {ixy:.6g}, {ixz:.6g}, {iyy:.6g}, {iyz:.6g}, {izz:.6g}) kg·m² are not a rigid body (need "
                f"m >= 0 and principal moments >= 0; they are {', '.join(f'{e:.6g}' for e in eig)})"
            )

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
    if kind is not None and not isinstance(kind, str):
        raise RobotFileError(f"{path}: [kinematics] type must be the string 'dh' or 'urdf', got {_toml_type(kind)} {kind!r:.60}")
    for key in ("file", "tcp_frame"):
        if key in kin and not isinstance(kin[key], str):
            raise RobotFileError(f"{path}: [kinematics] {key} must be a string, got {_toml_type(kin[key])} {kin[key]!r:.60}")
    if "joints" in kin and not (isinstance(kin["joints"], list) and all(isinstance(j, str) for j in kin["joints"])):
        raise RobotFileError(f"{path}: [kinematics] joints must be a list of joint names (strings), got {kin['joints']!r:.60}")
    for key in ("name", "description"):
        value = doc.get("robot", {}).get(key)
        if value is not None and not isinstance(value, str):
            raise RobotFileError(f"{path}: [robot] {key} must be a string, got {_toml_type(value)} {value!r:.60}")
    for key, table in doc.get("provenance", {}).items():
        if not isinstance(table, dict):
            raise RobotFileError(
                f"{path}: [provenance] {key} must be a table of field = \"text\" (e.g. [provenance.{key}]), "
                f"got {_toml_type(table)} {table!r:.60}"
            )
        for field, text in table.items():
            if not isinstance(text, str):
                raise RobotFileError(
                    f"{path}: [provenance.{key}] \"{field}\" must be a string, got {_toml_type(text)} {text!r:.60}"
                )
    if kind in _KIND_KEYS:
        other = [k for k in kin if k != "type" and k not in _KIND_KEYS[kind]]
        if other:
            raise RobotFileError(f"{path}: [kinematics] type = '{kind}' does not use {', '.join(other)}")
    drive = doc.get("drive", {})
    if ("coulomb_pos" in drive) != ("coulomb_neg" in drive):
        given, missing = ("coulomb_pos", "coulomb_neg") if "coulomb_pos" in drive else ("coulomb_neg", "coulomb_pos")
        raise RobotFileError(f"{path}: [drive] gives {given} but not {missing}; give both (motor side, N·m)")


def _toml_type(value) -> str:
    return {bool: "a boolean", str: "a string", int: "an integer", float: "a number", list: "an array",
            dict: "a table"}.get(type(value), type(value).__name__)


def _non_number(value):
    """The first leaf of a nested TOML array that is not an int or a float (booleans count as not), or None."""
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, list):
            stack.extend(v)
        elif isinstance(v, bool) or not isinstance(v, (int, float)):
            return v
    return None


def bundled_robots() -> list[str]:
    """Names of the robots shipped with pitom."""
    return sorted(p.stem for p in LIBRARY.glob("*.toml"))


_NAME_MAX = 4096  # characters of a name or path (PATH_MAX on Linux); longer is refused before the file system sees it


def _resolve(name_or_path) -> Path:
    if isinstance(name_or_path, os.PathLike):
        name_or_path = os.fspath(name_or_path)
    if not isinstance(name_or_path, str):
        raise RobotFileError(
            "load_robot: name_or_path must be a bundled robot's name or a robot TOML file's path (str or "
            f"os.PathLike), got {type(name_or_path).__name__} {name_or_path!r:.60}"
        )
    shown = name_or_path if len(name_or_path) <= 80 else name_or_path[:60] + f"... ({len(name_or_path)} characters)"
    if len(name_or_path) > _NAME_MAX or "\0" in name_or_path:
        raise RobotFileError(
            f"load_robot: name_or_path {shown!r} is not a robot name or a usable path "
            f"({'a NUL character' if len(name_or_path) <= _NAME_MAX else f'longer than {_NAME_MAX} characters'})"
        )
    p = Path(name_or_path)
    try:
        if p.suffix == ".toml" or p.exists():
            if p.is_dir():
                raise RobotFileError(f"robot file {p} is a folder, not a TOML file")
            if not p.is_file():
                raise RobotFileError(f"robot file {p} does not exist")
            return p
        candidate = LIBRARY / f"{name_or_path}.toml"
        found = candidate.is_file()
    except OSError as exc:  # a name too long for one path component, a path through a file, ...
        raise RobotFileError(f"load_robot: name_or_path {shown!r} is not a usable path: {exc.strerror}") from None
    if not found:
        raise RobotFileError(
            f"unknown robot {shown!r}: not a file and not bundled (bundled: {', '.join(bundled_robots())})"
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
    if isinstance(value, (list, int, float)):
        bad = _non_number(value)
        if bad is not None:
            raise RobotFileError(f"{path}: [{where}] {key} is not numeric: it holds {_toml_type(bad)} {bad!r:.60}")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise RobotFileError(f"{path}: [{where}] {key} is not numeric: {exc}") from None
    if n is not None and arr.shape[:1] != (n,):
        raise RobotFileError(f"{path}: [{where}] {key} has {arr.shape[:1] or 'no'} entries, expected {n}")
    if width is not None and n is not None and arr.shape[1:] != width:
        shape = (n,) + width if n is not None else width
        raise RobotFileError(f"{path}: [{where}] {key} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise RobotFileError(f"{path}: [{where}] {key} has non-finite entries")
    _check_bounds(arr, where if where == "configurations" else f"{where}.{key}", f"[{where}] {key}", path)
    return arr


def _check_bounds(arr: np.ndarray, field: str, shown: str, path, error=RobotFileError) -> None:
    """RobotFileError naming the key and the entry if arr leaves the range _BOUNDS gives for field."""
    hi, lo, unit = _BOUNDS[field]
    unit = f" {unit}" if unit else ""
    flat = arr.reshape(-1)
    over = np.flatnonzero(np.abs(flat) > hi)
    if over.size:
        i = int(over[0])
        raise error(
            f"{path}: {shown}[{i}] = {flat[i]:.6g}{unit} is beyond the physically sensible |value| ≤ {hi:g}{unit} "
            "(a typo or a unit error?)"
        )
    if lo is not None:
        under = np.flatnonzero((flat > 0) & (flat < lo))
        if under.size:
            i = int(under[0])
            raise error(
                f"{path}: {shown}[{i}] = {flat[i]:.6g}{unit} is below the physically sensible {lo:g}{unit} "
                "(a typo or a unit error?)"
            )


def load_robot(name_or_path) -> Robot:
    """Load a bundled robot by name ("planar2", "puma560", "heavy6") or a robot TOML file by path."""
    path = _resolve(name_or_path)
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise RobotFileError(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise RobotFileError(
            f"{path}: not UTF-8 text (TOML files are UTF-8): byte 0x{exc.object[exc.start]:02x} at offset {exc.start} "
            f"cannot be decoded ({exc.reason})"
        ) from None
    except OSError as exc:
        raise RobotFileError(f"{path}: cannot be read: {exc.strerror}") from None
    _check_schema(doc, path)
    for section in ("robot", "kinematics", "drive", "limits"):
        if section not in doc:
            raise RobotFileError(f"{path}: missing section [{section}]")
    meta, kin = doc["robot"], doc["kinematics"]
    name = meta.get("name", path.stem)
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
        for j in range(n):  # m >= 0 and a positive semi-definite rotational inertia (_not_a_rigid_body)
            if _not_a_rigid_body(mass[j], *inertia[j]) is not None:
                raise RobotFileError(
                    f"{path}: [links] joint {j + 1}: mass {mass[j]} kg and inertia {inertia[j].tolist()} kg·m² are "
                    "not a rigid body (need m >= 0 and principal moments >= 0)"
                )
        dh_args = (
            d,
            _array(kin, "a", "kinematics", path, n),
            _array(kin, "alpha", "kinematics", path, n),
            _array(kin, "offset", "kinematics", path, n, default=np.zeros(n)),
            mass,
            _array(links, "com", "links", path, n, width=(3,)),
            inertia,
            gravity,
        )
        q_range = {k: _array(limits_tab, k, "limits", path, n) for k in ("q_min", "q_max")}
        try:
            model, flange = build_dh_model(name, *dh_args, **q_range)
        except (RuntimeError, ValueError) as exc:  # Pinocchio's own checks raise untyped errors
            raise RobotFileError(f"{path}: the DH model could not be built: {exc}") from None
        tcp_joint = n
    elif kind == "urdf":
        model = urdf_model(path.parent / str(_get(kin, "file", "kinematics", path)), f"{path}: ")
        joints = kin.get("joints")
        if joints is not None:
            names = [model.names[i] for i in range(1, model.njoints)]
            if list(joints) != names:
                raise RobotFileError(f"{path}: URDF joints are {names}, the file expects {list(joints)}")
        model.gravity = pin.Motion(gravity, np.zeros(3))
        n = model.nv
        frame_name = _get(kin, "tcp_frame", "kinematics", path)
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
    try:  # before the limits it implies: a gear ratio of 0 is Drive's error, not a division by zero
        drive = Drive(**drive_kwargs)
    except RobotModelError as exc:
        raise RobotFileError(f"{path}: {exc}") from None
    for lim, motor in (("qd_max", drive.motor_speed_max / drive.gear_ratio),
                       ("tau_max", drive.gear_ratio * drive.motor_torque_max)):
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
        limits = Limits.from_drive(
            drive,
            _array(ltab, "q_min", "limits", path, n),
            _array(ltab, "q_max", "limits", path, n),
            qd_max=_array(ltab, "qd_max", "limits", path, n) if "qd_max" in ltab else None,
            tau_max=_array(ltab, "tau_max", "limits", path, n) if "tau_max" in ltab else None,
        )
        robot = Robot(
            name=name,
            model=model,
            tcp_parent_joint=tcp_joint,
            flange=flange,
            tool=tool,
            drive=drive,
            limits=limits,
            configurations=configurations,
            description=meta.get("description", ""),
            provenance=Provenance(
                sources=dict(prov.get("sources", {})),
                assumptions=dict(prov.get("assumptions", {})),
                file=str(path),
            ),
        )
    except RobotModelError as exc:
        raise RobotFileError(f"{path}: {exc}") from None
    _check_dynamics_finite(robot, path)
    _check_link_inertia_definite(robot, path)
    return robot


def _tip_pivots(M: np.ndarray, tol: float = 0.0) -> np.ndarray:
    """The pivots D_j of the symmetric M factorised from the tip, M = Lᵀ D L (L unit lower triangular): D_j =
    M[j, j] − M[j, j+1:] M[j+1:, j+1:]⁻¹ M[j+1:, j], computed from j = n−1 down; from the first D_j ≤ tol (then
    M[j:, j:] is not positive definite) on, the remaining entries are NaN."""
    n = M.shape[0]
    d = np.full(n, np.nan)
    for j in range(n - 1, -1, -1):
        b = M[j + 1:, j]
        d[j] = M[j, j] - (b @ np.linalg.solve(M[j + 1:, j + 1:], b) if j < n - 1 else 0.0)
        if not d[j] > tol:
            break
    return d


def _check_link_inertia_definite(robot: Robot, path, error=RobotFileError) -> None:
    """RobotFileError naming the joint unless the link inertia M_r(q) of (3.1a) is positive definite at the middle
    of the joint range and at every configuration of the robot inside the range (the file's, and "zero" if inside).

    The elastic plant solves M_r(q)q̈ = τ_J − C q̇ − G (3.1a) for q̈ by the articulated-body algorithm, which divides
    by each joint's articulated inertia about its axis, D_j = S_jᵀ I_j^A S_j, the pivots of M_r factorised from the
    tip (M_r = Lᵀ D L, Featherstone's LTDL): D_j is the Schur complement of joints j+1…n in M_r[j:, j:]. A joint
    whose links beyond carry no inertia about its axis with the joints beyond it free (zero masses and inertias,
    a massless last link) gives D_j = 0: the plant would divide by zero (compiled) or return NaN (Pinocchio).
    M = M_r + r²J_m of (5.1) is positive definite all the same, so the planner alone would not notice. A pivot is
    zero when D_j ≤ 1e-12 · max_k M_r[k, k] (the link inertia's own scale; 0 for an all-massless robot). A model
    singular only at isolated poses away from those checked (a point mass on massless links, stretched) is not
    caught here."""
    lim = robot.limits
    poses = [("the middle of the joint range", 0.5 * (lim.q_min + lim.q_max))]
    poses += [(f"configuration '{c}'", q) for c, q in robot.configurations.items()
              if np.all((q >= lim.q_min) & (q <= lim.q_max))]
    for cname, q in poses:
        M = robot.link_mass_matrix(q)
        scale = float(np.max(np.diag(M)))
        tol = 1e-12 * scale
        pivots = _tip_pivots(M, tol)
        for j in range(robot.dof - 1, -1, -1):  # from the tip: the ABA's order of D_j
            pivot = pivots[j]
            if not pivot > tol:
                raise error(
                    f"{path}: the link inertia M_r(q) of (3.1a) is singular at {cname} (q = "
                    f"{np.round(q, 6).tolist()}): joint {j + 1} ('{robot.model.names[j + 1]}') carries no inertia for "
                    f"its motion with the joints beyond it free (articulated inertia {pivot:.3g} kg·m², the largest "
                    f"diagonal entry of M_r being {scale:.3g} kg·m²); the elastic plant cannot accelerate that "
                    "joint's link. Give the links beyond it a mass and a rotational inertia (a massless link or "
                    "flange?)"
                )


def _check_dynamics_finite(robot: Robot, path, error=RobotFileError) -> None:
    """RobotFileError if the rigid model (5.1) is not finite at the middle of the joint range and at the
    file's configurations, at the speed limits and an acceleration of qd_max/(1 ms) (the bounds of
    _BOUNDS keep it so for DH files; a URDF brings its own numbers)."""
    lim = robot.limits
    mid = 0.5 * (lim.q_min + lim.q_max)
    qd, qdd = lim.qd_max, 1e3 * lim.qd_max
    for cname, q in [("the middle of the joint range", mid)] + [(f"configuration '{c}'", q)
                                                                for c, q in robot.configurations.items()]:
        with np.errstate(all="ignore"):
            try:
                values = (robot.mass_matrix(q), robot.inverse_dynamics(q, qd, qdd), robot.fk(q))
            except RobotModelError as exc:
                raise error(f"{path}: the model cannot be evaluated at {cname}: {exc}") from None
        for what, v in zip(("mass matrix M(q)", "inverse dynamics τ(q, qd_max, 1e3·qd_max)", "TCP pose"), values):
            if not np.all(np.isfinite(v)):
                raise error(
                    f"{path}: the {what} is not finite at {cname} (q = {np.round(q, 6).tolist()}): the file's "
                    "numbers overflow the dynamics; check the lengths, masses, inertias and drive data"
                )


def check_changed_robot(robot: Robot, where: str) -> None:
    """The load-time checks of a robot file, for a Robot changed after loading (:meth:`Robot.perturbed`,
    :meth:`Robot.with_drive`): its drive and link masses/inertias inside _BOUNDS, a finite rigid model
    (_check_dynamics_finite) and a positive-definite M_r (_check_link_inertia_definite); RobotModelError prefixed
    by ``where`` otherwise (a file's numbers get a RobotFileError at load; these come from the call)."""
    for key in _DRIVE_FIELDS:
        _check_bounds(getattr(robot.drive, key), f"drive.{key}", f"drive.{key}", where, RobotModelError)
    model = robot.model
    inertias = [model.inertias[i] for i in range(1, model.njoints)]
    _check_bounds(np.array([I.mass for I in inertias]), "links.mass", "link masses", where, RobotModelError)
    _check_bounds(np.array([I.inertia for I in inertias]), "links.inertia", "link inertias", where, RobotModelError)
    _check_dynamics_finite(robot, where, RobotModelError)
    _check_link_inertia_definite(robot, where, RobotModelError)
