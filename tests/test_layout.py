"""The test tree itself: pytest imports test modules by basename (no packages), so two test files
with the same name in different folders break collection of the whole suite."""

from collections import Counter
from pathlib import Path


def test_test_module_basenames_are_unique():
    here = Path(__file__).resolve().parent
    names = Counter(p.name for p in here.rglob("test_*.py"))
    assert [n for n, c in names.items() if c > 1] == []
