"""Programs as TOML or JSON documents, for programs that other software generates.

The same model as the RAPID text, in the same units (mm, degrees, mm/s), read through the same
:class:`~pitom.program.rapid.Scope`, so the data and the errors are those of RAPID; places are
named by key (``moves[2].to``) instead of line:column. Schema (docs/programs.md)::

    [program]  name = "chapter5"
    [robtargets]   p1 = { pos = [x, y, z], quat = [qw, qx, qy, qz], conf = [cf1, cf4, cf6, cfx] }
                   (or the RAPID array: p1 = [[x, y, z], [qw, qx, qy, qz]])
    [jointtargets] home = [j1, ..., jn]
    [speeds]  name = [v_tcp, v_ori]      [zones]  name = radius      [tools]  name = { pos, quat }
    [[moves]]  instr = "MoveJ" | "MoveL" | "MoveC" | "MoveAbsJ" | "WaitTime"
               to = "p1" (or an inline target), via = "p2" (MoveC), speed = "v1000" or 1000,
               zone = "z20" or 20 or "fine", tool = "tool0" (default), time = 0.5 (WaitTime)
"""

from __future__ import annotations

import json
import math
import tomllib

from .build import Node
from .model import NO_AXIS, Program, ProgramError, Where, digest_of
from .rapid import MAX_INSTRUCTIONS, Scope

_TOP = ("program", "robtargets", "jointtargets", "speeds", "zones", "tools", "moves")
_MOVE_KEYS = {"instr", "to", "via", "speed", "zone", "tool", "time", "conf"}


def _node(value, key: str) -> Node:
    where = Where(key=key)
    if isinstance(value, bool):
        return Node(str(value).upper(), where)
    if isinstance(value, (int, float)):
        try:
            return Node(float(value), where)
        except OverflowError:  # (a JSON or TOML integer beyond a float's range)
            raise ProgramError(f"the number {str(value)[:20]}… ({len(str(value))} digits) is too large", where) from None
    if isinstance(value, str):
        return Node(value, where)
    if isinstance(value, list):
        return Node([_node(v, f"{key}[{i}]") for i, v in enumerate(value)], where)
    raise ProgramError(f"{type(value).__name__} value is not allowed here", where)


def _pose_table(value, key: str, kind: str) -> Node:
    """{pos, quat[, conf]} -> the RAPID array [[pos], [quat](, [conf], [eax])]; a list passes through."""
    if isinstance(value, list):
        return _node(value, key)
    if not isinstance(value, dict):
        raise ProgramError(f"a {kind} must be a table {{pos = [...], quat = [...]}} or a RAPID array", Where(key=key))
    allowed = {"pos", "quat", "conf"} if kind == "robtarget" else {"pos", "quat"}
    for k in value:
        if k not in allowed:
            raise ProgramError(f"unknown key '{k}' (a {kind} has {', '.join(sorted(allowed))})", Where(key=f"{key}.{k}"))
    for k in ("pos", "quat"):
        if k not in value:
            raise ProgramError(f"a {kind} needs '{k}'", Where(key=key))
    parts = [_node(value["pos"], f"{key}.pos"), _node(value["quat"], f"{key}.quat")]
    if "conf" in value:
        parts += [_node(value["conf"], f"{key}.conf"), Node([Node(NO_AXIS, Where(key=key))] * 6, Where(key=key))]
    node = Node(parts, Where(key=key))
    if kind == "tooldata":  # [robhold, tframe, loaddata]
        node = Node([Node("TRUE", Where(key=key)), node, Node([Node(0.0, Where(key=key))], Where(key=key))],
                    Where(key=key))
    return node


def program_from_dict(doc: dict, source: str = "<document>", digest: str = "") -> Program:
    """A Program from a parsed TOML/JSON document (see the module docstring)."""
    if not isinstance(doc, dict):
        raise ProgramError(f"a program document must be a table/object, got {type(doc).__name__}", None, source)
    for k in doc:
        if k not in _TOP:
            raise ProgramError(f"unknown section '{k}' (known: {', '.join(_TOP)})", Where(key=k), source)
    scope = Scope(source)
    try:
        for section, typ in (("speeds", "speeddata"), ("zones", "zonedata"), ("tools", "tooldata"),
                             ("robtargets", "robtarget"), ("jointtargets", "jointtarget")):
            table = doc.get(section, {})
            if not isinstance(table, dict):
                raise ProgramError(f"[{section}] must be a table of name = value", Where(key=section))
            for name, value in table.items():
                key = f"{section}.{name}"
                if typ in ("robtarget", "tooldata"):
                    node = _pose_table(value, key, typ)
                else:
                    node = _node(value, key)
                scope.declare("CONST", typ, name, node, Where(key=key), Where(key=key))
        moves = doc.get("moves")
        if not isinstance(moves, list) or not moves:
            raise ProgramError("the document needs a non-empty [[moves]] list", Where(key="moves"))
        if len(moves) > MAX_INSTRUCTIONS:
            raise ProgramError(f"the document has {len(moves)} moves, more than {MAX_INSTRUCTIONS}; pitom runs programs "
                               "up to that size", Where(key="moves"))
        out = []
        for i, mv in enumerate(moves):
            key = f"moves[{i}]"
            if not isinstance(mv, dict):
                raise ProgramError("a move must be a table", Where(key=key))
            for k in mv:
                if k not in _MOVE_KEYS:
                    raise ProgramError(f"unknown key '{k}' (a move has {', '.join(sorted(_MOVE_KEYS))})",
                                       Where(key=f"{key}.{k}"))
            instr = mv.get("instr")
            if not isinstance(instr, str):
                raise ProgramError("a move needs instr = \"MoveJ\" | \"MoveL\" | \"MoveC\" | \"MoveAbsJ\" | \"WaitTime\"",
                                   Where(key=key))
            if instr.lower() not in ("movej", "movel", "movec", "moveabsj", "waittime"):
                raise ProgramError(f"unknown instr '{instr}' (MoveJ, MoveL, MoveC, MoveAbsJ, WaitTime)",
                                   Where(key=f"{key}.instr"))
            where = Where(key=key, text=instr)
            if instr.lower() == "waittime":
                args = [_node(mv.get("time", math.nan), f"{key}.time")]
            else:
                args = []
                if instr.lower() == "movec":
                    if "via" not in mv:
                        raise ProgramError("MoveC needs via", where)
                    args.append(_target_arg(mv["via"], f"{key}.via"))
                if "to" not in mv:
                    raise ProgramError(f"{instr} needs to", where)
                args.append(_target_arg(mv["to"], f"{key}.to"))
                for field, default in (("speed", None), ("zone", None), ("tool", "tool0")):
                    if field not in mv and default is None:
                        raise ProgramError(f"{instr} needs {field}", where)
                    args.append(_node(mv.get(field, default), f"{key}.{field}"))
            got = scope.instruction(instr, args, [], where, Where(key=f"{key}.instr"))
            if got == "call":
                raise ProgramError(f"unknown instr '{instr}'", Where(key=f"{key}.instr"))
            if got is not None:
                out.append(got)
    except ProgramError as exc:
        raise exc.in_source(source) from None
    meta = doc.get("program", {})
    if not isinstance(meta, dict):
        raise ProgramError("[program] must be a table (name = \"...\")", Where(key="program"), source)
    for k in meta:
        if k != "name":
            raise ProgramError(f"unknown key '{k}' ([program] has name)", Where(key=f"program.{k}"), source)
    name = meta.get("name", "program")
    if not isinstance(name, str) or not name.strip():
        raise ProgramError(f"program.name must be a non-empty string, got {name!r}", Where(key="program.name"), source)
    return Program(name=str(name), instructions=tuple(out), source=source,
                   digest=digest or digest_of(json.dumps(doc, sort_keys=True)), notes=tuple(scope.notes))


def _target_arg(value, key):
    if isinstance(value, dict):
        return _pose_table(value, key, "robtarget")
    return _node(value, key)


def program_from_toml(text: str, source: str = "<toml>") -> Program:
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProgramError(f"not valid TOML: {exc}", None, source) from None
    return program_from_dict(doc, source, digest_of(text))


def program_from_json(text: str, source: str = "<json>") -> Program:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ProgramError(f"not valid JSON: {exc.msg}", Where(line=exc.lineno, column=exc.colno), source) from None
    return program_from_dict(doc, source, digest_of(text))
