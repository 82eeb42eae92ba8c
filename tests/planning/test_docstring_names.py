"""The planning stage's docstrings and comments name what exists (issue 13): every ``tvp.X``, ``_core.X``,
``_dense.X``, ``_driver.X``, ``_lower.X``, ``klc.X`` (and ``X.Y`` below it) written in pitom/planning/*.py resolves to
an attribute of that module."""

from __future__ import annotations

import importlib
import io
import re
import tokenize
from pathlib import Path

import pytest

import pitom.planning

MODULES = ("tvp", "_core", "_dense", "_driver", "_lower", "klc")
_REF = re.compile(r"(?<![\w])(?:pitom\.planning)?\.?(" + "|".join(MODULES) + r")\.([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)?)")
_SOURCES = sorted(Path(pitom.planning.__file__).parent.glob("*.py"))


def _refs(path):
    """(line, module, name) of each reference in the file's strings and comments (code is not scanned: ``klc`` is
    also a local name there); a name ending in ``*`` (``_core.F_*``) is a family, not a member."""
    src = path.read_text(encoding="utf-8")
    for tok in tokenize.generate_tokens(io.StringIO(src).readline):
        if tok.type not in (tokenize.STRING, tokenize.COMMENT):
            continue
        for m in _REF.finditer(tok.string):
            if tok.string[m.end():m.end() + 1] == "*":
                continue
            yield tok.start[0] + tok.string.count("\n", 0, m.start()), m.group(1), m.group(2)


def _resolves(mod, dotted):
    obj = importlib.import_module(f"pitom.planning.{mod}")
    for part in dotted.split("."):
        if not hasattr(obj, part):
            return False
        obj = getattr(obj, part)
    return True


def test_the_pattern_finds_references():
    """The scan is not vacuous: the sources name these modules' members many times."""
    assert sum(1 for p in _SOURCES for _ in _refs(p)) > 20


@pytest.mark.parametrize("path", _SOURCES, ids=lambda p: p.name)
def test_named_members_exist(path):
    stale = [f"{path.name}:{line}: {mod}.{name}" for line, mod, name in _refs(path)
             if name != "py" and not _resolves(mod, name)]  # "_core.py": a file
    assert not stale, "names of removed members: " + ", ".join(stale)
