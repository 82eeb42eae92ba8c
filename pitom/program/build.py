"""From raw values (numbers, names, nested lists, each with its place) to the program model.

Shared by the RAPID reader (:mod:`pitom.program.rapid`) and the TOML/JSON reader
(:mod:`pitom.program.document`), so both accept the same data and give the same errors.
RAPID's units are read here: mm, degrees, mm/s, deg/s; the model holds SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .model import NO_AXIS, JointTarget, ProgramError, RobTarget, Speed, Tool, Where, Zone

# RAPID's predefined speeddata (v_tcp [mm/s]; v_ori 500 deg/s for all of them)
SPEEDS = (5, 10, 20, 30, 40, 50, 60, 80, 100, 150, 200, 300, 400, 500, 600, 800, 1000, 1500, 2000, 2500,
          3000, 4000, 5000, 6000, 7000)
V_ORI_DEFAULT = 500.0  # [deg/s] of the predefined speeddata
# RAPID's predefined zonedata (pzone_tcp [mm]); fine is a stop point
ZONES = (0, 1, 5, 10, 15, 20, 30, 40, 50, 60, 80, 100, 150, 200)


@dataclass(frozen=True)
class Node:
    """One raw value and where it stands: ``value`` is a float, a str (a name) or a list of Nodes."""

    value: object
    where: Where

    def is_list(self) -> bool:
        return isinstance(self.value, list)

    def shown(self) -> str:
        if isinstance(self.value, list):
            return "[" + ", ".join(n.shown() for n in self.value) + "]"
        if isinstance(self.value, float):
            return f"{self.value:g}"
        return str(self.value)


def _err(msg: str, node_or_where) -> ProgramError:
    where = node_or_where.where if isinstance(node_or_where, Node) else node_or_where
    return ProgramError(msg, where)


def numbers(node: Node, n: int | None, what: str) -> list[float]:
    """A flat list of ``n`` finite numbers (any length for None)."""
    if not node.is_list():
        raise _err(f"{what} must be a list of numbers, got '{node.shown()}'", node)
    out = []
    for item in node.value:
        if not isinstance(item.value, float) or isinstance(item.value, bool):
            raise _err(f"{what}: '{item.shown()}' is not a number", item)
        if not math.isfinite(item.value):
            raise _err(f"{what}: '{item.shown()}' is not finite", item)
        out.append(item.value)
    if n is not None and len(out) != n:
        raise _err(f"{what} needs {n} numbers, got {len(out)} ('{node.shown()}')", node)
    return out


def _parts(node: Node, what: str, allowed: tuple) -> list[Node]:
    if not node.is_list() or not all(p.is_list() for p in node.value) or len(node.value) not in allowed:
        raise _err(f"{what} must be a list of {' or '.join(map(str, allowed))} lists, got '{node.shown()}'", node)
    return node.value


def quaternion(node: Node, what: str) -> tuple:
    q = np.array(numbers(node, 4, f"{what} orientation [q1, q2, q3, q4]"))
    norm = float(np.linalg.norm(q))
    # RAPID accepts an orientation normalised to about 1e-5 and normalises it; a clear non-unit one is an error
    if not abs(norm - 1.0) <= 1e-3:
        raise _err(f"{what}: orientation {node.shown()} is not a unit quaternion (norm {norm:.6g})", node)
    return tuple(float(v) for v in q / norm)


def external_axes(node: Node, what: str) -> None:
    """extjoint [eax_a, ..., eax_f]: every entry must be 9E+09 (no external axis)."""
    vals = numbers(node, 6, f"{what} external axes [eax_a, ..., eax_f]")
    for letter, item, v in zip("abcdef", node.value, vals):
        if not abs(v - NO_AXIS) <= 1e-6 * NO_AXIS:
            raise _err(f"{what}: external axis eax_{letter} = {item.shown()}; pitom's robots have no external axes "
                       "(write 9E+09 for 'none')", item)


def robtarget(name: str, node: Node) -> RobTarget:
    """[[x, y, z], [q1, q2, q3, q4]] or the full [[x, y, z], [q1..q4], [cf1, cf4, cf6, cfx],
    [eax_a..eax_f]] (mm; quaternion qw first)."""
    what = f"robtarget {name}"
    parts = _parts(node, what, (2, 4))
    pos = numbers(parts[0], 3, f"{what} position [x, y, z]")
    quat = quaternion(parts[1], what)
    conf = None
    if len(parts) == 4:
        cf = numbers(parts[2], 4, f"{what} confdata [cf1, cf4, cf6, cfx]")
        for item, v in zip(parts[2].value, cf):
            if v != int(v):
                raise _err(f"{what}: confdata entry '{item.shown()}' is not a whole number", item)
        conf = tuple(int(v) for v in cf)
        external_axes(parts[3], what)
    return RobTarget(name, tuple(1e-3 * v for v in pos), quat, conf, node.where)


def jointtarget(name: str, node: Node) -> JointTarget:
    """[[j1, ..., jn], [eax_a..eax_f]] as RAPID writes it, or a flat [j1, ..., jn] (degrees)."""
    what = f"jointtarget {name}"
    if node.is_list() and node.value and all(p.is_list() for p in node.value):
        parts = _parts(node, what, (2,))
        joints = numbers(parts[0], None, f"{what} robot axes [rax_1, ...]")
        external_axes(parts[1], what)
    else:
        joints = numbers(node, None, f"{what} robot axes")
    if not joints:
        raise _err(f"{what} has no axes", node)
    return JointTarget(name, tuple(math.radians(v) for v in joints), node.where)


def speed(node: Node, named: dict) -> Speed:
    """A speeddata: a name (v5 ... v7000, or a declared one) or [v_tcp, v_ori, v_leax, v_reax]
    (mm/s, deg/s)."""
    if node.is_list():
        vals = numbers(node, None, "speeddata [v_tcp, v_ori, v_leax, v_reax]")
        if len(vals) not in (1, 2, 4):
            raise _err(f"speeddata needs [v_tcp, v_ori, v_leax, v_reax], got '{node.shown()}'", node)
        return _speed_checked(node.shown(), vals[0], vals[1] if len(vals) > 1 else None, node)
    if isinstance(node.value, float):
        return _speed_checked(f"{node.value:g}", node.value, None, node)
    name = str(node.value)
    if name.lower() in named:
        return named[name.lower()]
    if name.lower().startswith("v") and name[1:].isdigit() and int(name[1:]) in SPEEDS:
        return Speed(name, 1e-3 * int(name[1:]), math.radians(V_ORI_DEFAULT))
    raise _err(f"unknown speeddata '{name}': use v5 ... v7000 ({', '.join(f'v{v}' for v in SPEEDS)}), "
               "[v_tcp, v_ori, v_leax, v_reax] in mm/s and deg/s, or declare it", node)


def _speed_checked(name, v_tcp, v_ori, node) -> Speed:
    if not (math.isfinite(v_tcp) and v_tcp > 0):
        raise _err(f"speeddata '{name}': the TCP speed must be finite and > 0 mm/s", node)
    if v_ori is not None and not (math.isfinite(v_ori) and v_ori > 0):
        raise _err(f"speeddata '{name}': the orientation speed must be finite and > 0 deg/s", node)
    return Speed(name, 1e-3 * v_tcp, None if v_ori is None else math.radians(v_ori))


def zone(node: Node, named: dict) -> Zone:
    """A zonedata: ``fine``, z0 ... z200, a declared one, or [finep, pzone_tcp, ...] (mm)."""
    if node.is_list():
        items = list(node.value)
        if items and isinstance(items[0].value, str) and items[0].value.upper() in ("TRUE", "FALSE"):
            items[0] = Node(1.0 if items[0].value.upper() == "TRUE" else 0.0, items[0].where)  # finep: a bool
        vals = numbers(Node(items, node.where), None, "zonedata [finep, pzone_tcp, pzone_ori, ...]")
        if len(vals) < 2:
            raise _err(f"zonedata needs at least [finep, pzone_tcp], got '{node.shown()}'", node)
        if not (math.isfinite(vals[1]) and vals[1] >= 0):
            raise _err(f"zonedata '{node.shown()}': pzone_tcp must be finite and >= 0 mm", node)
        return Zone(node.shown(), 0.0 if vals[0] else 1e-3 * vals[1])
    if isinstance(node.value, float):
        if not (math.isfinite(node.value) and node.value >= 0):
            raise _err(f"zone '{node.shown()}' must be finite and >= 0 mm", node)
        return Zone(f"{node.value:g}", 1e-3 * node.value)
    name = str(node.value)
    low = name.lower()
    if low in named:
        return named[low]
    if low == "fine":
        return Zone(name, 0.0)
    if low.startswith("z") and name[1:].isdigit() and int(name[1:]) in ZONES:
        return Zone(name, 1e-3 * int(name[1:]))
    raise _err(f"unknown zonedata '{name}': use fine, z0 ... z200 ({', '.join(f'z{z}' for z in ZONES)}), "
               "[finep, pzone_tcp, ...] in mm, or declare it", node)


def tool(name: str, node: Node) -> Tool:
    """tooldata [robhold, [[x, y, z], [q1..q4]], loaddata] (mm): only the TCP frame is used."""
    what = f"tooldata {name}"
    if not node.is_list() or len(node.value) < 2:
        raise _err(f"{what} must be [robhold, [[x, y, z], [q1, q2, q3, q4]], loaddata], got '{node.shown()}'", node)
    frame = _parts(node.value[1], f"{what} tframe", (2,))
    pos = numbers(frame[0], 3, f"{what} TCP position [x, y, z]")
    q = quaternion(frame[1], what)
    from .model import quaternion_matrix

    X = np.eye(4)
    X[:3, :3] = quaternion_matrix(q)
    X[:3, 3] = 1e-3 * np.array(pos)
    return Tool(name, tuple(float(v) for v in X.ravel()))


def wait_time(node: Node) -> float:
    if not isinstance(node.value, float) or not (math.isfinite(node.value) and node.value >= 0):
        raise _err(f"WaitTime needs a time >= 0 s, got '{node.shown()}'", node)
    return float(node.value)
