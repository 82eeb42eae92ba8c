"""Studies that reproduce the thesis' experiments: ``pitom study NAME [--json FILE]``.

A study is a module ``pitom/studies/<name>.py`` with

* ``DESCRIPTION``: one line for ``pitom study --help``;
* ``configure(parser)``: adds its own options to an ``argparse`` parser (optional);
* ``run(args) -> list[dict]``: the rows, each ``{"case": ..., metric: value, ...}`` with plain
  floats/strings/bools, printed as a table and written by ``--json FILE`` as
  ``{"study": NAME, "rows": [...]}``.
"""

from __future__ import annotations

import importlib
import pkgutil


def available() -> dict:
    """name -> module of every study in this package."""
    out = {}
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(mod, "run"):
            out[info.name] = mod
    return out


def format_table(rows: list[dict]) -> str:
    """Rows as an aligned text table (columns in first-seen order)."""
    if not rows:
        return "(no rows)"
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)

    def fmt(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)

    cells = [[fmt(r.get(c, "")) for c in cols] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(cols)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(cols, widths))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(v.ljust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join(lines)
