"""The default job (``make demo``, ``pitom demo``): the thesis' Chapter 5 experiment.

Section 5.5, Table 5.3, on puma560 (the bundled arm closest to the thesis' HA006B: a six-axis arm
of the same class whose stiffness was fitted to the HA006B's 10 Hz / 21 Hz modes, see
``pitom/robot/library/puma560.toml``): the shipped program ``chapter5`` — J–L–L from the home pose,
100 mm between waypoints, 20 mm zones — at 100, 500 and 1000 mm/s with the torque limits at 80 %,
under the conventional scheme (TVP + 160 ms double SMA + PD with rigid feedforward (3.6)) and the
proposed one (TVP + 80 ms double SMA + PD with elastic feedforward (4.27)). It is ``pitom run``
with its defaults and writes ``demo-out/index.html`` and ``demo-out/run.json``.

The Chapter 4 comparison that ``pitom demo`` ran before is ``pitom study compare --figures DIR``.
"""

from __future__ import annotations

from pathlib import Path


def demo_argv(out="demo-out") -> list[str]:
    """The ``pitom`` arguments of the default job, writing into ``out``."""
    return ["run", "--out", str(out), "--json", str(Path(out) / "run.json")]
