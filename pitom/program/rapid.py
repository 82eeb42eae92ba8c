"""Reading robot programs written in the RAPID subset of docs/programs.md.

The grammar (``rapid.lark``, parsed by lark's LALR parser) accepts the shape of a program;
:class:`Scope` then gives it meaning: declarations become targets, speeds, zones and tools;
instructions become :class:`~pitom.program.model.Instruction` s. Every error is a
:class:`~pitom.program.model.ProgramError` naming the line:column and the offending token — a
syntax error as much as an unknown target or a speeddata that does not exist.
"""

from __future__ import annotations

import functools
from pathlib import Path

from lark import Lark, Transformer, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

from . import build
from .build import Node
from .model import Instruction, Program, ProgramError, Tool, Where, digest_of

_GRAMMAR = Path(__file__).with_name("rapid.lark")

# declaration types pitom knows, lower case -> what they become
DATA_TYPES = ("robtarget", "jointtarget", "speeddata", "zonedata", "tooldata", "num", "wobjdata")


@functools.lru_cache(maxsize=1)
def _parser() -> Lark:
    return Lark(_GRAMMAR.read_text(), parser="lalr", propagate_positions=True, maybe_placeholders=False)


def _where(meta_or_tok, lines=None) -> Where:
    line = getattr(meta_or_tok, "line", 0) or 0
    col = getattr(meta_or_tok, "column", 0) or 0
    text = ""
    if lines and 0 < line <= len(lines):
        text = lines[line - 1].strip()
        if len(text) > 70:
            text = text[:67] + "..."
    return Where(line=line, column=col, text=text)


@v_args(meta=True)
class _ToNodes(Transformer):
    """Parse tree -> plain tuples of Nodes (values) and ("decl" | "instr" | "proc", ...)."""

    def __init__(self, lines):
        super().__init__()
        self.lines = lines

    def signed(self, meta, items):
        return Node(float(items[0]), _where(items[0], self.lines))

    def ref(self, meta, items):
        return Node(str(items[0]), _where(items[0], self.lines))

    def array(self, meta, items):
        return Node(list(items), _where(meta, self.lines))

    def optarg(self, meta, items):
        return ("opt", str(items[0]), items[1] if len(items) > 1 else None, _where(items[0], self.lines))

    def arg(self, meta, items):
        return ("arg", items[0], [o for o in items[1:]])

    def bare_optargs(self, meta, items):
        return ("opts", list(items))

    def storage(self, meta, items):
        return str(items[0]).upper()

    def decl(self, meta, items):
        storage, typ, name, value = items
        return ("decl", storage, str(typ), str(name), value, _where(meta, self.lines), _where(typ, self.lines),
                _where(name, self.lines))

    def instr(self, meta, items):
        name = items[0]
        args, opts = [], []
        for it in items[1:]:
            if it[0] == "opt":
                opts.append(it)
            elif it[0] == "opts":
                opts.extend(it[1])
            else:
                args.append(it[1])
                opts.extend(it[2])
        return ("instr", str(name), args, opts, _where(meta, self.lines), _where(name, self.lines))

    def proc(self, meta, items):
        return ("proc", str(items[0]), list(items[1:]), _where(items[0], self.lines))

    def module_attrs(self, meta, items):
        return ("attrs",)

    def module(self, meta, items):
        body = [i for i in items[1:] if not (isinstance(i, tuple) and i[0] == "attrs")]
        return ("module", str(items[0]), body)

    def bare(self, meta, items):
        return ("bare", None, list(items))

    def header(self, meta, items):
        return ("header",)

    def start(self, meta, items):
        return [i for i in items if i[0] != "header"][0] if items else ("bare", None, [])


def _syntax_error(exc: UnexpectedInput, text: str, source: str) -> ProgramError:
    lines = text.splitlines()
    line, col = getattr(exc, "line", 0) or 0, getattr(exc, "column", 0) or 0
    if isinstance(exc, UnexpectedToken) and exc.token.type == "$END" or isinstance(exc, UnexpectedEOF):
        line = max(1, len(lines))
        col = len(lines[-1]) + 1 if lines else 1
        what = "the program ends too early"
        tok = "end of file"
    elif isinstance(exc, UnexpectedCharacters):
        tok = text[exc.pos_in_stream] if 0 <= exc.pos_in_stream < len(text) else "?"
        what = f"unexpected character '{tok}'"
    else:
        tok = str(exc.token)
        what = f"unexpected '{tok}'"
    expected = sorted(getattr(exc, "expected", None) or getattr(exc, "allowed", None) or ())
    pretty = [_TOKEN_NAMES.get(e, e.lower()) for e in expected if not e.startswith("__")]
    hint = f"; expected {', '.join(sorted(set(pretty))[:8])}" if pretty else ""
    where = Where(line=line, column=col, text=(lines[line - 1].strip() if 0 < line <= len(lines) else ""))
    return ProgramError(f"syntax error: {what}{hint}", where, source)


_TOKEN_NAMES = {
    "SEMICOLON": "';'", "COMMA": "','", "LSQB": "'['", "RSQB": "']'", "LPAR": "'('", "RPAR": "')'",
    "NAME": "a name", "SIGNED_NUMBER": "a number", "__ANON_0": "':='", "_ENDMODULE": "ENDMODULE",
    "_ENDPROC": "ENDPROC", "_PROC": "PROC", "_MODULE": "MODULE", "CONST": "CONST", "VAR": "VAR", "PERS": "PERS",
    "BACKSLASH": "'\\'", "_LOCAL": "LOCAL", "_TASK": "TASK", "COLON": "':'", "EQUAL": "'='", "HEADER": "'%%%'",
}


_OPT_NAMES = {"v": "V", "z": "Z", "wobj": "WObj"}


class Scope:
    """Declarations by lower-case name (RAPID names are case-insensitive) and the instruction
    builder shared by the RAPID and the TOML/JSON readers."""

    def __init__(self, source: str):
        self.source = source
        self.targets: dict = {}  # name -> RobTarget | JointTarget
        self.speeds: dict = {}
        self.zones: dict = {}
        self.tools: dict = {"tool0": Tool("tool0")}
        self.nums: dict = {}
        self.use_conf = {"j": True, "l": True}
        self.notes: list[str] = []
        self.calls = 0  # PROC calls inlined so far (bounded by MAX_INSTRUCTIONS)

    def error(self, msg, where) -> ProgramError:
        return ProgramError(msg, where, self.source)

    _TABLES = ("targets", "speeds", "zones", "tools", "nums")  # the data tables (use_conf is a state, not data)

    def tables(self) -> tuple:
        """The data tables in use now, for :meth:`restore` (a routine's scope gets tables of its own, so the caller's
        are not changed while it runs)."""
        return tuple(getattr(self, n) for n in self._TABLES)

    def restore(self, saved: tuple) -> None:
        for n, table in zip(self._TABLES, saved):
            setattr(self, n, table)

    def mark_module(self) -> None:
        """The module's data is declared: what every routine sees (:meth:`enter_routine`)."""
        self._module = tuple(dict(t) for t in self.tables())  # (copies: main declares its own data after it)

    def enter_routine(self) -> None:
        """A routine's scope: the module's data and nothing of its caller's routine data."""
        self.restore(tuple(dict(t) for t in getattr(self, "_module", self.tables())))  # (fresh copies per call)

    def _taken(self, name, where):
        low = name.lower()
        for table in (self.targets, self.speeds, self.zones, self.tools, self.nums):
            if low in table and low != "tool0":
                raise self.error(f"'{name}' is declared twice", where)

    def declare(self, storage: str, typ: str, name: str, value: Node, where: Where, type_where: Where) -> None:
        low_t = typ.lower()
        if low_t not in DATA_TYPES:
            raise self.error(f"unknown data type '{typ}'; pitom reads {', '.join(DATA_TYPES)}", type_where)
        self._taken(name, where)
        value = self._resolve_refs(value)
        try:
            if low_t == "robtarget":
                self.targets[name.lower()] = build.robtarget(name, value)
            elif low_t == "jointtarget":
                self.targets[name.lower()] = build.jointtarget(name, value)
            elif low_t == "speeddata":
                s = build.speed(value, self.speeds)
                self.speeds[name.lower()] = type(s)(name, s.tcp, s.ori)
            elif low_t == "zonedata":
                z = build.zone(value, self.zones)
                self.zones[name.lower()] = type(z)(name, z.radius)
            elif low_t == "tooldata":
                t = build.tool(name, value)
                self.tools[name.lower()] = t
            elif low_t == "num":
                if not isinstance(value.value, float):
                    raise build._err(f"num {name} must be a number, got '{value.shown()}'", value)
                self.nums[name.lower()] = value.value
            elif low_t == "wobjdata":
                self.notes.append(f"{where}: wobjdata {name} is read but not used (targets are in the base frame, wobj0)")
                self.nums[name.lower()] = None
        except ProgramError as exc:
            raise exc.in_source(self.source) from None

    def _resolve_refs(self, node: Node) -> Node:
        """Replace names of declared nums inside a value by their numbers (``9E9`` written as a name
        or a num constant), leaving every other name as it is."""
        if node.is_list():
            return Node([self._resolve_refs(n) for n in node.value], node.where)
        if isinstance(node.value, str) and node.value.lower() in self.nums and self.nums[node.value.lower()] is not None:
            return Node(float(self.nums[node.value.lower()]), node.where)
        return node

    # ------------------------------------------------------------------ instructions
    def _target(self, node: Node, what: str, instr: str, inline_name: str):
        if node.is_list():
            if what == "jointtarget":
                return build.jointtarget(inline_name, node)
            return build.robtarget(inline_name, node)
        if not isinstance(node.value, str):
            raise self.error(f"{instr}: '{node.shown()}' is not a target", node.where)
        t = self.targets.get(node.value.lower())
        if t is None:
            known = ", ".join(v.name for v in self.targets.values()) or "none declared"
            raise self.error(f"{instr}: unknown target '{node.value}' (declared: {known})", node.where)
        return t

    def _tool(self, node: Node, instr: str) -> Tool:
        if not isinstance(node.value, str) or node.value.lower() not in self.tools:
            known = ", ".join(t.name for t in self.tools.values())
            raise self.error(f"{instr}: unknown tool '{node.shown()}' (declared: {known})", node.where)
        return self.tools[node.value.lower()]

    def instruction(self, name: str, args: list, opts: list, where: Where, name_where: Where):
        """One instruction -> an Instruction, None (a setting such as ConfL), or a list (a PROC call)."""
        low = name.lower()
        kinds = {"movej": "MoveJ", "movel": "MoveL", "movec": "MoveC", "moveabsj": "MoveAbsJ"}
        optmap = {}
        for _, oname, oval, owhere in opts:
            optmap[oname.lower()] = (oname, oval, owhere)
        try:
            if low in ("confj", "confl"):
                if set(optmap) - {"on", "off"} or len(optmap) != 1 or args:
                    raise self.error(f"{name} takes \\On or \\Off", where)
                self.use_conf[low[-1]] = "on" in optmap
                return None
            if low == "waittime":
                self._no_opts(name, optmap, ())
                if len(args) != 1:
                    raise self.error(f"WaitTime takes one time [s], got {len(args)} arguments", where)
                arg = self._resolve_refs(args[0])
                return Instruction("WaitTime", where, duration=build.wait_time(arg))
            if low in kinds:
                kind = kinds[low]
                n_targets = 2 if kind == "MoveC" else 1
                if len(args) != n_targets + 3:
                    form = {"MoveC": "MoveC via, target, speed, zone, tool",
                            "MoveAbsJ": "MoveAbsJ jointtarget, speed, zone, tool"}.get(kind, f"{kind} target, speed, zone, tool")
                    raise self.error(f"{kind} needs {n_targets + 3} arguments ({form}), got {len(args)}", where)
                self._no_opts(name, optmap, ("v", "z", "wobj"))
                args = [self._resolve_refs(a) for a in args]
                what = "jointtarget" if kind == "MoveAbsJ" else "robtarget"
                targets = [self._target(a, what, kind, f"<line {where.line} target {i + 1}>")
                           for i, a in enumerate(args[:n_targets])]
                from .model import JointTarget

                for t, a in zip(targets, args[:n_targets]):
                    if kind == "MoveAbsJ" and not isinstance(t, JointTarget):
                        raise self.error(f"MoveAbsJ needs a jointtarget, '{a.shown()}' is a robtarget", a.where)
                    if kind in ("MoveL", "MoveC") and isinstance(t, JointTarget):
                        raise self.error(f"{kind} needs a robtarget, '{a.shown()}' is a jointtarget", a.where)
                sp = build.speed(args[n_targets], self.speeds)
                zn = build.zone(args[n_targets + 1], self.zones)
                if "v" in optmap:
                    v = optmap["v"][1]
                    if v is None or not isinstance(v.value, float):
                        raise self.error(f"{kind}: \\V needs a speed in mm/s", optmap["v"][2])
                    sp = build.speed(v, {})
                if "z" in optmap:
                    z = optmap["z"][1]
                    if z is None or not isinstance(z.value, float):
                        raise self.error(f"{kind}: \\Z needs a zone radius in mm", optmap["z"][2])
                    zn = build.zone(z, {})
                if "wobj" in optmap:
                    w = optmap["wobj"][1]
                    if w is None or not isinstance(w.value, str) or w.value.lower() != "wobj0":
                        raise self.error(f"{kind}: only \\WObj:=wobj0 (the base frame) is supported", optmap["wobj"][2])
                tl = self._tool(args[n_targets + 2], kind)
                use_conf = self.use_conf["j" if kind in ("MoveJ", "MoveAbsJ") else "l"]
                return Instruction(kind, where, target=targets[-1], via=targets[0] if kind == "MoveC" else None,
                                   speed=sp, zone=zn, tool=tl, use_conf=use_conf)
        except ProgramError as exc:
            raise exc.in_source(self.source) from None
        return "call"

    def _no_opts(self, name, optmap, allowed):
        for low, (oname, _, owhere) in optmap.items():
            if low not in allowed:
                ok = ", ".join(f"\\{_OPT_NAMES.get(a, a)}" for a in allowed) or "none"
                raise self.error(f"{name}: optional argument \\{oname} is not supported (supported: {ok})", owhere)


#: The most instructions a program may expand to, its PROC calls inlined (a plan of that many moves takes minutes)
MAX_INSTRUCTIONS = 10_000


def _walk(scope: Scope, items, procs: dict, out: list, depth: int = 0) -> None:
    for item in items:
        if item[0] == "decl":
            _, storage, typ, name, value, where, type_where, _ = item
            scope.declare(storage, typ, name, value, where, type_where)
        elif item[0] == "instr":
            _, name, args, opts, where, name_where = item
            got = scope.instruction(name, args, opts, where, name_where)
            if got == "call":
                proc = procs.get(name.lower())
                if proc is None or args or opts:
                    known = "MoveJ, MoveL, MoveC, MoveAbsJ, WaitTime, ConfJ, ConfL"
                    if procs:
                        known += " or a PROC of the module (" + ", ".join(p[1] for p in procs.values()) + ")"
                    raise scope.error(f"unknown instruction '{name}'; pitom runs {known}", name_where)
                if depth > 20:
                    raise scope.error(f"PROC {name} calls itself too deep (recursion)", name_where)
                # the routine's data is its own (RAPID: created at each call, seen only inside the routine): the
                # called PROC sees the module's data and declares its own; the caller's tables come back after it
                scope.calls += 1
                if scope.calls > MAX_INSTRUCTIONS:  # (PROCs that emit nothing still cost their walk: 3^21 calls)
                    raise scope.error(f"the program makes more than {MAX_INSTRUCTIONS} PROC calls (inlined); pitom runs "
                                      "programs up to that size", name_where)
                saved = scope.tables()
                scope.enter_routine()
                try:
                    _walk(scope, proc[2], procs, out, depth + 1)
                finally:
                    scope.restore(saved)
            elif got is not None:
                out.append(got)
                if len(out) > MAX_INSTRUCTIONS:  # (PROCs calling each other twice a level: 2^depth moves)
                    raise scope.error(f"the program expands to more than {MAX_INSTRUCTIONS} instructions (its "
                                      "PROC calls inlined); pitom runs programs up to that size", where)


def parse_program(text: str, source: str = "<program>") -> Program:
    """Read a RAPID program (a MODULE with ``PROC main()``, or bare declarations and instructions)."""
    if not isinstance(text, str):
        raise ProgramError(f"a program must be text, got {type(text).__name__}", None, source)
    try:
        tree = _parser().parse(text)
    except UnexpectedInput as exc:
        raise _syntax_error(exc, text, source) from None
    lines = text.splitlines()
    try:
        kind, name, body = _ToNodes(lines).transform(tree)
    except VisitError as exc:  # pragma: no cover - a transformer bug, not bad input
        raise ProgramError(f"could not read the program: {exc.orig_exc}", None, source) from None
    scope = Scope(source)
    out: list = []
    if kind == "module":
        decls = [i for i in body if i[0] == "decl"]
        procs = {}
        for p in (i for i in body if i[0] == "proc"):
            if p[1].lower() in procs:
                raise scope.error(f"PROC {p[1]} is defined twice", p[3])
            procs[p[1].lower()] = p
        _walk(scope, decls, {}, [])
        scope.mark_module()
        main = procs.get("main")
        if main is None:
            raise scope.error(f"MODULE {name} has no PROC main() (it has: {', '.join(p[1] for p in procs.values()) or 'none'})",
                              Where(line=1, column=1))
        _walk(scope, main[2], {k: v for k, v in procs.items() if k != "main"}, out)
    else:
        name = Path(source).stem if source and not source.startswith("<") else "program"
        _walk(scope, body, {}, out)
    if not any(i.kind != "WaitTime" for i in out):
        raise scope.error("the program has no move instruction (MoveJ, MoveL, MoveC, MoveAbsJ)", Where(line=1, column=1))
    return Program(name=str(name), instructions=tuple(out), source=source, digest=digest_of(text),
                   notes=tuple(scope.notes))

