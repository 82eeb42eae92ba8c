"""Short robot programs for the `pitom run` tests: a corner on puma560 from its home pose."""

import numpy as np

HOME_TCP_MM = np.array([596.30314857, -150.05, 657.47573234])  # puma560's home TCP [mm], tool z along +x
QUAT = "[0.707107, 0, 0.707107, 0]"


def corner_program(d1, d2, *, length=40.0, zone=10, speed=200) -> str:
    """RAPID text: from home ``length`` mm along d1, then ``length`` mm along d2 through a corner of
    ``zone`` mm, at ``speed`` mm/s, stopping at the end."""
    a = HOME_TCP_MM + length * np.asarray(d1, dtype=float)
    b = a + length * np.asarray(d2, dtype=float)
    fmt = lambda p: "[" + ", ".join(f"{v:.4f}" for v in p) + "]"  # noqa: E731
    return f"""MODULE Corner
  ! from puma560's home: {length:g} mm along {list(d1)}, then {length:g} mm along {list(d2)}
  CONST robtarget a := [{fmt(a)}, {QUAT}];
  CONST robtarget b := [{fmt(b)}, {QUAT}];
  PROC main()
    MoveL a, v{speed}, z{zone}, tool0;
    MoveL b, v{speed}, fine, tool0;
  ENDPROC
ENDMODULE
"""
