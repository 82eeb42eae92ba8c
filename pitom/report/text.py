"""Plain-text tables that fit a terminal (100 columns by default)."""

from __future__ import annotations


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def table(header: list, rows: list, width: int = 100) -> str:
    """An aligned table; columns that do not fit ``width`` are moved into further blocks (the first
    column repeated in each)."""
    cells = [[_fmt(v) for v in r] for r in rows]
    head = [str(h) for h in header]
    widths = [max([len(head[i])] + [len(r[i]) for r in cells]) for i in range(len(head))]
    # a column that cannot fit beside the first even alone is cut (its cells end in "...")
    first = min(widths[0], width // 2)
    room = max(8, width - first - 2)
    limits = [first] + [room] * (len(head) - 1)
    if any(w > lim for w, lim in zip(widths, limits)):
        clip = lambda t, n: t if len(t) <= n else t[: n - 3] + "..."  # noqa: E731
        head = [clip(h, n) for h, n in zip(head, limits)]
        cells = [[clip(c, n) for c, n in zip(r, limits)] for r in cells]
        widths = [max([len(head[i])] + [len(r[i]) for r in cells]) for i in range(len(head))]
    blocks, cur, used = [], [0], widths[0]
    for i in range(1, len(head)):
        if used + 2 + widths[i] > width and len(cur) > 1:
            blocks.append(cur)
            cur, used = [0], widths[0]
        cur.append(i)
        used += 2 + widths[i]
    blocks.append(cur)
    out = []
    for b in blocks:
        if out:
            out.append("")
        out.append("  ".join(head[i].ljust(widths[i]) for i in b).rstrip())
        out.append("  ".join("-" * widths[i] for i in b))
        for r in cells:
            out.append("  ".join(r[i].ljust(widths[i]) for i in b).rstrip())
    return "\n".join(out)


def rows_table(rows: list[dict], width: int = 100, key: str | None = None) -> str:
    """Study rows ({column: value}) as a table of ``width`` columns at most: as given when it fits,
    otherwise transposed (one line per metric, one column per row, labelled by ``key`` or the first
    column), split into blocks of columns if the rows are many."""
    if not rows:
        raise ValueError("no rows")
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    plain = table(cols, [[r.get(c, "") for c in cols] for r in rows], width=10**6)
    if max(len(line) for line in plain.splitlines()) <= width:
        return plain
    key = key or cols[0]
    names = [_fmt(r.get(key, i + 1)) for i, r in enumerate(rows)]
    body = [[c] + [r.get(c, "") for r in rows] for c in cols if c != key]
    return table([key] + names, body, width=width)
