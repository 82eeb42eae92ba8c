"""Robot programs: a RAPID subset (and the same model from TOML/JSON), read into
:class:`~pitom.program.model.Program` and turned into motion moves for a robot.

* :func:`load_program` — a file (``.mod``/``.prg``/any text: RAPID; ``.toml``; ``.json``) or the
  name of a bundled program (``chapter5``: the thesis' Chapter 5 experiment).
* :func:`parse_program` — RAPID text; :func:`program_from_dict` — a parsed document.
* :func:`pitom.program.compile.compile_program` — targets to joint space (IK branch by confdata)
  and moves for :func:`pitom.motion.plan_motion`.

The language: docs/programs.md.
"""

from __future__ import annotations

from pathlib import Path

from .document import program_from_dict, program_from_json, program_from_toml
from .model import Instruction, JointTarget, Program, ProgramError, RobTarget, Speed, Tool, Where, Zone
from .rapid import parse_program

LIBRARY = Path(__file__).with_name("library")


def bundled_programs() -> list[str]:
    """Names of the programs shipped with pitom."""
    return sorted(p.stem for p in LIBRARY.glob("*.mod"))


def load_program(name_or_path) -> Program:
    """Read a program file, or a bundled program by name."""
    p = Path(name_or_path)
    if not p.exists() and not p.suffix and (LIBRARY / f"{p.name}.mod").is_file():
        p = LIBRARY / f"{p.name}.mod"
    if p.is_dir():
        raise ProgramError(f"program {p} is a folder, not a file")
    if not p.is_file():
        raise ProgramError(f"program file {p} does not exist (bundled programs: {', '.join(bundled_programs())})")
    try:
        text = p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ProgramError(f"program file {p} is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    suffix = p.suffix.lower()
    if suffix == ".toml":
        return program_from_toml(text, str(p))
    if suffix == ".json":
        return program_from_json(text, str(p))
    return parse_program(text, str(p))


__all__ = [
    "Instruction",
    "JointTarget",
    "LIBRARY",
    "Program",
    "ProgramError",
    "RobTarget",
    "Speed",
    "Tool",
    "Where",
    "Zone",
    "bundled_programs",
    "load_program",
    "parse_program",
    "program_from_dict",
    "program_from_json",
    "program_from_toml",
]
