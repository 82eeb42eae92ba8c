"""Numbers a message reports, read back and compared with a tolerance instead of matched as text.

A float printed in a message depends on every rounding before it (CPU, BLAS, libm, compiler), so a test
that matches its digits can fail on another machine although the library is right. Tests match the
message's words and read its numbers with :func:`reported`; :func:`assert_reports` compares a number with
the independently computed value, within half a unit of the last printed digit (the printing) plus the
method's own tolerance.
"""

from __future__ import annotations

import re

_NUMBER = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"


def reported(text: str, pattern: str) -> list[float]:
    """The numbers in text at the ``{}`` placeholders of pattern (a regex; each ``{}`` stands for one
    number); AssertionError naming the pattern if the text does not match."""
    rx = pattern.replace("{}", _NUMBER)
    m = re.search(rx, str(text))
    assert m is not None, f"message does not match {pattern!r}: {text}"
    return [float(g) for g in m.groups()]


def print_tolerance(token: str) -> float:
    """Half a unit of the last digit of a printed number ("0.809" → 5e-4, "1.5e+03" → 50)."""
    mant, _, exp = token.lower().partition("e")
    decimals = len(mant.partition(".")[2])
    return 0.5 * 10.0 ** (-decimals) * 10.0 ** (int(exp) if exp else 0)


def assert_reports(text: str, pattern: str, expected, tol: float = 0.0) -> None:
    """Each number of text at pattern's placeholders equals expected (a number or a sequence) within half a
    unit of its last printed digit plus tol."""
    rx = pattern.replace("{}", _NUMBER)
    m = re.search(rx, str(text))
    assert m is not None, f"message does not match {pattern!r}: {text}"
    want = list(expected) if isinstance(expected, (list, tuple)) else [expected]
    assert len(want) == len(m.groups())
    for token, w in zip(m.groups(), want):
        assert abs(float(token) - w) <= print_tolerance(token) + tol, (
            f"reported {token}, expected {w} (± {print_tolerance(token)} printing + {tol}) in: {text}")
