"""The layout of the tree: test modules (pytest imports them by basename, so two test files with the same
name in different folders break collection of the whole suite), and the package's one-way data flow."""

from collections import Counter
from pathlib import Path


def test_test_module_basenames_are_unique():
    here = Path(__file__).resolve().parent
    names = Counter(p.name for p in here.rglob("test_*.py"))
    assert [n for n, c in names.items() if c > 1] == []


def test_no_test_imports_from_conftest():
    """``from conftest import ...`` binds to whichever folder's conftest was imported first when the
    whole tree runs; shared helpers live in uniquely named ``*_support.py`` modules instead."""
    here = Path(__file__).resolve().parent
    offenders = [str(p.relative_to(here)) for p in here.rglob("*.py")
                 if "from conftest import" in p.read_text() and p.name != "test_layout.py"]
    assert offenders == []


# --------------------------------------------------------------------------------- the package's data flow
import ast  # noqa: E402

PITOM = Path(__file__).resolve().parent.parent / "pitom"
# README "Layout": each stage imports only stages before it (program/ reads text into robot quantities
# only; job/ is the pipeline of `pitom run` over everything above it)
RANK = {"errors": 0, "robot": 1, "program": 1.5, "path": 2, "planning": 3, "motion": 4, "shaping": 5,
        "control": 6, "sim": 7, "analysis": 8, "report": 9, "studies": 10, "job": 11, "demo": 12, "cli": 13,
        "__init__": 14, "__main__": 15}


def _imports(path: Path, stage: str):
    """(line, imported top-level pitom stage or module) of every pitom import in one file."""
    rel = path.relative_to(PITOM).parts
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level > 0:
            base = list(rel[:-1])[: len(rel) - node.level] if node.level > 1 else list(rel[:-1])
            full = base + (node.module.split(".") if node.module else [])
            targets = [full[0]] if full else [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("pitom."):
            targets = [node.module.split(".")[1]]
        elif isinstance(node, ast.Import):
            targets = [a.name.split(".")[1] for a in node.names if a.name.startswith("pitom.")]
        else:
            continue
        for t in targets:
            if t != stage:
                yield node.lineno, t


def test_each_stage_imports_only_the_stages_above_it():
    bad = []
    for path in PITOM.rglob("*.py"):
        rel = path.relative_to(PITOM).parts
        stage = rel[0].removesuffix(".py")
        assert stage in RANK, f"pitom/{'/'.join(rel)}: stage {stage!r} has no place in the data flow (RANK)"
        for line, target in _imports(path, stage):
            if target == "__version__":
                continue
            if target not in RANK or RANK[target] >= RANK[stage]:
                bad.append(f"pitom/{'/'.join(rel)}:{line} ({stage}) imports {target}")
    assert bad == []


def test_only_report_imports_matplotlib_and_only_cli_parses_arguments():
    bad = []
    for path in PITOM.rglob("*.py"):
        rel = path.relative_to(PITOM).parts
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) and node.level == 0 else [])
            for n in names:
                if n.split(".")[0] == "matplotlib" and rel[0] != "report":
                    bad.append(f"pitom/{'/'.join(rel)}:{node.lineno} imports matplotlib")
                if n == "argparse" and rel[0] != "cli.py":
                    bad.append(f"pitom/{'/'.join(rel)}:{node.lineno} imports argparse")
    assert bad == []
