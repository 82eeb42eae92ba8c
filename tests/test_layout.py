"""The test tree itself: pytest imports test modules by basename (no packages), so two test files
with the same name in different folders break collection of the whole suite."""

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
