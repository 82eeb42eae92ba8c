"""The program model: what a robot program says, in SI units, independent of how it was written.

Built from RAPID text by :func:`pitom.program.parse_program` or from a TOML/JSON document by
:func:`pitom.program.program_from_dict`. Every item carries a :class:`Where` (line and column in
the text, or the key path in a document) that every error about it names.

Units: positions [m], joint angles [rad], TCP speed [m/s], orientation speed [rad/s], zone radius
[m] (0 = a fine point), wait [s]. Quaternions are (qw, qx, qy, qz), normalised.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import PitomError

NO_AXIS = 9e9  # RAPID's value of an external axis that is not there (9E+09)


class ProgramError(PitomError, ValueError):
    """A robot program that cannot be read or run: the message names the line:column (or the
    document key) and the offending token or value."""

    def __init__(self, message: str, where: "Where | None" = None, source: str | None = None):
        self.where = where
        self.source = source
        self.detail = message
        super().__init__(where_text(where, source) + message)

    def in_source(self, source: str) -> "ProgramError":
        """The same error, naming the program file ``source`` (if it does not already)."""
        return self if self.source else ProgramError(self.detail, self.where, source)


def where_text(where: "Where | None", source: str | None) -> str:
    """``"prog.mod:12:5: "`` (a text), ``"prog.toml: moves[2]: "`` (a document), ``"line 12:5: "``
    without a file name; ``""`` for neither."""
    if where is None or (not where.line and not where.key):
        return f"{source}: " if source else ""
    if where.key:
        return f"{source}: {where.key}: " if source else f"{where.key}: "
    return f"{source}:{where.line}:{where.column}: " if source else f"line {where.line}:{where.column}: "


@dataclass(frozen=True)
class Where:
    """A place in a program: ``line``:``column`` (1-based) in a text, or ``key`` in a document."""

    line: int = 0
    column: int = 0
    key: str = ""
    text: str = ""  # the instruction or declaration as written (one line, shortened)

    def __str__(self) -> str:
        if self.key:
            return self.key
        return f"line {self.line}:{self.column}"


@dataclass(frozen=True)
class RobTarget:
    """A TCP pose target: ``position`` (3,) [m] in the base frame (wobj0), ``quaternion`` (qw, qx,
    qy, qz); ``conf`` = RAPID confdata (cf1, cf4, cf6, cfx) or None when not given."""

    name: str
    position: tuple
    quaternion: tuple
    conf: tuple | None
    where: Where = field(default=Where(), compare=False)

    def pose(self) -> np.ndarray:
        """(4, 4) homogeneous TCP pose [m]."""
        X = np.eye(4)
        X[:3, :3] = quaternion_matrix(self.quaternion)
        X[:3, 3] = self.position
        return X


@dataclass(frozen=True)
class JointTarget:
    """A joint-space target: ``joints`` [rad], one per robot axis."""

    name: str
    joints: tuple
    where: Where = field(default=Where(), compare=False)


@dataclass(frozen=True)
class Speed:
    """speeddata: TCP speed ``tcp`` [m/s] and reorientation speed ``ori`` [rad/s] (None: not limited
    by the program)."""

    name: str
    tcp: float
    ori: float | None = None


@dataclass(frozen=True)
class Zone:
    """zonedata: corner radius ``radius`` [m] of the TCP around a waypoint, 0 for ``fine``."""

    name: str
    radius: float


@dataclass(frozen=True)
class Tool:
    """tooldata reduced to what the motion needs: the TCP frame ``tcp`` (4, 4) [m] in the flange frame.
    ``tool0`` is the TCP the robot file defines (None)."""

    name: str
    tcp: tuple | None = None  # flattened (4, 4) or None for the robot's own TCP

    def matrix(self):
        return None if self.tcp is None else np.array(self.tcp, dtype=float).reshape(4, 4)


MOVE_KINDS = ("MoveJ", "MoveL", "MoveC", "MoveAbsJ", "WaitTime")


@dataclass(frozen=True)
class Instruction:
    """One motion instruction: ``kind`` in :data:`MOVE_KINDS`; ``target`` a RobTarget (MoveJ, MoveL,
    MoveC) or JointTarget (MoveAbsJ, or MoveJ to a jointtarget); ``via`` the circle point of MoveC;
    ``duration`` [s] of WaitTime; ``use_conf``: False after ``ConfJ \\Off`` / ``ConfL \\Off`` (the
    branch nearest the previous target is taken, as RAPID does)."""

    kind: str
    where: Where
    target: RobTarget | JointTarget | None = None
    via: RobTarget | None = None
    speed: Speed | None = None
    zone: Zone | None = None
    tool: Tool = Tool("tool0")
    duration: float = 0.0
    use_conf: bool = True

    @property
    def what(self) -> str:
        """``"MoveL p2"``, ``"WaitTime 0.5"``."""
        if self.kind == "WaitTime":
            return f"WaitTime {self.duration:g}"
        return self.kind if self.target is None else f"{self.kind} {self.target.name}"

    @property
    def label(self) -> str:
        """``"line 12:5: MoveL p2"``: how motion errors and events name this instruction."""
        return f"{self.where}: {self.what}"


@dataclass(frozen=True)
class Program:
    """A parsed program: its ``name``, the ``instructions`` in execution order, the ``source`` file
    name (for messages), ``digest`` = sha256 of the text it was read from, and ``notes`` (things
    read but not used, e.g. a second PROC)."""

    name: str
    instructions: tuple
    source: str = "<program>"
    digest: str = ""
    notes: tuple = ()

    def moves(self):
        return tuple(i for i in self.instructions if i.kind != "WaitTime")


def digest_of(text: str | bytes) -> str:
    data = text.encode() if isinstance(text, str) else text
    return hashlib.sha256(data).hexdigest()


def quaternion_matrix(q) -> np.ndarray:
    """Rotation matrix of the unit quaternion (qw, qx, qy, qz) (RAPID's orient order)."""
    w, x, y, z = (float(v) for v in q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def matrix_quaternion(R) -> tuple:
    """(qw, qx, qy, qz) with qw ≥ 0 of a rotation matrix (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = (0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s)
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = ((R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s)
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = ((R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = ((R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s)
    q = np.array(q)
    if q[0] < 0:
        q = -q
    return tuple(float(v) for v in q / np.linalg.norm(q))
