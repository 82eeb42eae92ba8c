"""fix1 D6: what the feedforward's at-rest fix moves in the Chapter 4 study (half circle): the residual vibration of
Cases III and IV under the duration reading (and all four under the bandwidth reading).

``--old-while-moving``: ElasticFeedforward's FULL stencils summed left to right as before fix1 wherever the reference
is not at rest, the grouped sums only at rest (q̇ = q̈ = q⁽³⁾ = q⁽⁴⁾ = 0): attributes a change to the at-rest term.

Run:  PYTHONPATH=<tree> .venv/bin/python benchmarks/fix1_arc_vibration.py [--old-while-moving]
"""

import sys

import numpy as np
import pinocchio as pin

import pitom
from pitom.control import feedforward as F
from pitom.studies import compare as C


def _old_while_moving():
    orig = F.ElasticFeedforward.link_torque_derivatives

    def patched(self, q, qd, qdd, q3, q4):
        rest = not (np.any(qd) or np.any(qdd) or np.any(q3) or np.any(q4))
        if rest or self.second_derivative is F.SecondDerivative.SIMPLIFIED:
            return orig(self, q, qd, qdd, q3, q4)
        model, data, h = self._model, self._data, self.fd_step
        tau0 = pin.rnea(model, data, q, qd, qdd).copy()
        t = {s: pin.rnea(model, data, *F.taylor_point((q, qd, qdd, q3, q4), s * h)).copy() for s in (-2, -1, 1, 2)}
        tau_d = (t[-2] - 8.0 * t[-1] + 8.0 * t[1] - t[2]) / (12.0 * h)
        tau_dd = (-t[-2] + 16.0 * t[-1] - 30.0 * tau0 + 16.0 * t[1] - t[2]) / (12.0 * h * h)
        return tau0, tau_d, tau_dd

    F.ElasticFeedforward.link_torque_derivatives = patched


def main(argv):
    if "--old-while-moving" in argv:
        _old_while_moving()
    print(f"pitom from {pitom.__file__}{' (old sums while moving)' if '--old-while-moving' in argv else ''}")
    st, res = C.run_study(C.StudyOptions())
    for r in res:
        row = r.row()
        print(f"bandwidth {r.case.value:3s} vibration {row['vibration_mm']:.6g} mm, first mode {row['vibration_f1_mm']:.6g} mm")
    opt = C.StudyOptions(filter_reading=C.FilterReading.DURATION)
    rows = {}
    for c in (C.Case.III, C.Case.IV):
        rows[c] = C.run_case(c, st, opt).row()
        print(f"duration  {c.value:3s} vibration {rows[c]['vibration_mm']:.6g} mm, first mode "
              f"{rows[c]['vibration_f1_mm']:.6g} mm", flush=True)
    print(f"duration IV/III {rows[C.Case.IV]['vibration_mm'] / rows[C.Case.III]['vibration_mm']:.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
