"""Robots the user brings: ``pitom robot init FILE.urdf`` (a robot TOML skeleton wrapping a URDF),
the bundled UR5 wrapper (``--robot ur5``, the URDF of the example-robot-data package), and the
robot argument of ``pitom run`` (a bundled name, a TOML file, or a bare URDF, which is refused with
the way to wrap it).

A URDF holds the links, joint ranges, speed and effort limits, but nothing about the drives pitom
simulates: gear ratio, motor inertia, joint stiffness, friction. The skeleton takes what the URDF
states and fills the rest with the rules below, every such number marked ``ASSUMPTION`` in the file
and listed under ``[provenance.assumptions]``:

* gear ratio 100 (a harmonic drive of a collaborative arm);
* link-side limits = the URDF's: motor peak torque = effort / r, motor peak speed = velocity · r;
* motor inertia J_m = 1e-6 kg·m² per N·m of effort (reflected r² J_m = 0.01 · effort kg·m²);
* joint stiffness k = 100 N·m/rad per N·m of effort (a harmonic drive's order of magnitude);
* no friction, no joint damping;
* ``home`` = all zeros inside the ranges — edit it to a pose away from singularities.
"""

from __future__ import annotations

import importlib.metadata
import tempfile
from pathlib import Path

import numpy as np

from ..errors import RobotFileError

GEAR_RATIO = 100.0
INERTIA_PER_NM = 1e-6  # [kg·m² per N·m of effort]
STIFFNESS_PER_NM = 100.0  # [N·m/rad per N·m of effort]

UR5_URDF = "ur_description/urdf/ur5_robot.urdf"  # inside example-robot-data's robots/ folder
WRAPPERS = Path(__file__).resolve().parents[1] / "robot" / "library" / "urdf"


def _fmt(values) -> str:
    return "[" + ", ".join(f"{float(v):.6g}" for v in values) + "]"


def skeleton(urdf_path, *, name: str | None = None, urdf_ref: str | None = None) -> str:
    """The robot TOML text wrapping ``urdf_path`` (see the module docstring). ``urdf_ref`` is the
    ``file`` entry written (default: the URDF's absolute path)."""
    from ..robot.loader import urdf_model

    urdf = Path(urdf_path)
    model = urdf_model(urdf)
    if model.nv == 0:
        raise RobotFileError(f"{urdf} has no actuated joints")
    if model.nq != model.nv:
        raise RobotFileError(f"{urdf}: only revolute/prismatic joints are supported (continuous joints have nq != nv)")
    joints = [model.names[i] for i in range(1, model.njoints)]
    frames = [f.name for f in model.frames]
    tcp = "tool0" if "tool0" in frames else frames[-1]
    effort = np.array(model.effortLimit, dtype=float)
    velocity = np.array(model.velocityLimit, dtype=float)
    lo, hi = np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit)
    missing = [joints[j] for j in range(len(joints)) if not (effort[j] > 0 and velocity[j] > 0)]
    if missing:
        raise RobotFileError(f"{urdf}: joints {', '.join(missing)} give no <limit effort=... velocity=...>; "
                             "pitom needs both (set them in the URDF)")
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo < hi)):
        raise RobotFileError(f"{urdf}: every joint needs a finite range <limit lower=... upper=...>")
    r = np.full(model.nv, GEAR_RATIO)
    home = np.clip(np.zeros(model.nv), lo, hi)
    robot_name = name or urdf.stem
    ref = urdf_ref or str(urdf.resolve())
    return f"""# {robot_name} - written by `pitom robot init {urdf.name}`: the URDF's kinematics, inertias and
# limits, plus drives pitom needs and the URDF does not state. Every number marked ASSUMPTION is a
# rule of thumb (docs/programs.md, "Your own robot"): replace it with the robot's data sheet values.
[robot]
name = "{robot_name}"
description = "{robot_name} from {urdf.name} (drives assumed, see [provenance.assumptions])"
gravity = [0.0, 0.0, -9.81]

[kinematics]
type = "urdf"
file = "{ref}"
tcp_frame = "{tcp}"
joints = [{", ".join(f'"{j}"' for j in joints)}]

[drive]
gear_ratio = {_fmt(r)}          # ASSUMPTION: 100 (harmonic drive)
motor_inertia = {_fmt(INERTIA_PER_NM * effort)}   # ASSUMPTION: 1e-6 kg*m^2 per N*m of URDF effort
stiffness = {_fmt(STIFFNESS_PER_NM * effort)}     # ASSUMPTION: 100 N*m/rad per N*m of URDF effort
damping = {_fmt(np.zeros(model.nv))}              # ASSUMPTION: none
viscous = {_fmt(np.zeros(model.nv))}              # ASSUMPTION: no friction
coulomb_pos = {_fmt(np.zeros(model.nv))}          # ASSUMPTION: no friction
coulomb_neg = {_fmt(np.zeros(model.nv))}          # ASSUMPTION: no friction
motor_torque_max = {_fmt(effort / r)}   # from the URDF effort limit / gear_ratio
motor_speed_max = {_fmt(velocity * r)}  # from the URDF velocity limit * gear_ratio

[limits]
q_min = {_fmt(lo)}   # from the URDF
q_max = {_fmt(hi)}   # from the URDF

[configurations]
home = {_fmt(home)}   # ASSUMPTION: zeros; edit to a pose away from singularities (the start of `pitom run`)

[provenance.sources]
"kinematics" = "{urdf.name}"
"links" = "{urdf.name} (inertial tags)"
"limits" = "{urdf.name} (limit tags); tau_max = effort, qd_max = velocity"

[provenance.assumptions]
"drive.gear_ratio" = "not in the URDF; 100"
"drive.motor_inertia" = "not in the URDF; 1e-6 kg*m^2 per N*m of effort"
"drive.stiffness" = "not in the URDF; 100 N*m/rad per N*m of effort"
"drive.damping" = "not in the URDF; none"
"drive.friction" = "not in the URDF; none"
"configurations.home" = "zeros (edit)"
"""


def example_robot_data_urdf(relative: str = UR5_URDF) -> Path:
    """The path of a URDF shipped by the example-robot-data package (``pip install
    example-robot-data``, pinned in pitom's ``urdf`` and ``test`` extras)."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise RobotFileError("the UR5 comes from the example-robot-data package, which is not installed: "
                             "pip install 'pitom[urdf]' (example-robot-data==6.0.0)") from None
    for f in dist.files or ():
        if str(f).replace("\\", "/").endswith("robots/" + relative):
            path = Path(dist.locate_file(f))
            if path.is_file():
                return path
    raise RobotFileError(f"example-robot-data is installed but has no {relative}")


def resolve_robot(spec: str, option: str = "--robot"):
    """The Robot for ``--robot``: a bundled name, ``ur5`` (the wrapper in robot/library/urdf with the
    URDF from example-robot-data), a robot TOML file; a bare URDF is refused with how to wrap it."""
    from ..robot import bundled_robots, load_robot

    p = Path(spec)
    if p.suffix.lower() == ".urdf":
        raise RobotFileError(
            f"{option} {spec}: a URDF alone lacks the drives pitom simulates (gear ratios, motor inertia, joint "
            f"stiffness, friction). Wrap it: `pitom robot init {spec} -o {p.with_suffix('.toml').name}` writes a "
            f"robot TOML with every assumed number marked; review it, then pass {option} {p.with_suffix('.toml').name}")
    wrapper = WRAPPERS / f"{spec}.toml"
    if not p.exists() and spec not in bundled_robots() and wrapper.is_file():
        return load_wrapper(wrapper)
    try:
        return load_robot(spec)
    except RobotFileError as exc:  # an unknown name: the URDF wrappers are robots of --robot too
        names = wrapper_names()
        if "unknown robot" in str(exc) and names:
            raise RobotFileError(f"{exc}; URDF wrappers: {', '.join(names)}") from None
        raise


def load_wrapper(wrapper: Path):
    """A bundled URDF wrapper: its ``file`` names the URDF inside example-robot-data; the loader reads
    files relative to the TOML, so the TOML is read with that entry replaced by the installed path."""
    import tomllib

    from ..robot import load_robot

    text = wrapper.read_text()
    doc = tomllib.loads(text)
    rel = doc["kinematics"]["file"]
    urdf = example_robot_data_urdf(rel)
    line = f'file = "{rel}"'
    if line not in text:
        raise RobotFileError(f"{wrapper}: expected the line {line}")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / wrapper.name
        path.write_text(text.replace(line, f'file = "{urdf.as_posix()}"'))
        return load_robot(path)


def wrapper_names() -> list[str]:
    return sorted(p.stem for p in WRAPPERS.glob("*.toml"))
