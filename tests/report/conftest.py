"""The report tests' headless browser (tests/report/browser_support.py), one per module; skipped where none can be had."""

import pytest

from browser_support import install_browser


@pytest.fixture(scope="module")
def browser():
    path, why = install_browser()
    if path is None:
        pytest.skip(f"no headless browser can be had: {why}")
    return path
