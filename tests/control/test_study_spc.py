"""`pitom study spc`: the module contract of pitom/studies and the shape of its rows."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from pitom.studies import available
from pitom.studies import spc as study


def test_study_contract_and_rows():
    assert "spc" in available() and study.DESCRIPTION
    parser = argparse.ArgumentParser()
    study.configure(parser)
    args = parser.parse_args(["--no-observer", "--settle", "0.6"])
    rows = study.run(args)
    names = [r["case"] for r in rows]
    assert len(rows) == 7 and names[0].startswith("C1") and names[-2].startswith("C1 f-SPC at a = 1.8")
    assert names[-1].startswith("C1 f-SPC at a = 2.2")
    for r in rows:
        for k in ("case", "link_states", "stopped", "path_err_peak_mm", "path_err_rms_mm", "u_peak_frac"):
            assert k in r
        for v in r.values():
            assert isinstance(v, (str, float, int, bool)) and not (isinstance(v, float) and math.isnan(v))
        if r["stopped"] == "completed":
            assert r["residual_mm"] >= 0 and r["settle_0.1mm_s"] >= 0
    json.dumps({"study": "spc", "rows": rows}, allow_nan=False)
    # (6.64): a = 1.8 violates it — the sampled loop has a pole in the right half plane (measured
    # +1.5 1/s with the 10 % model error); the control a = 2.2 does not (−2.8 1/s). The 10 mrad
    # following-error stop trips for both on this line, so it is not the evidence.
    assert rows[-2]["loop_max_re_1_s"] > 0.5
    assert rows[-1]["loop_max_re_1_s"] < -0.5
    for r in rows[:3]:  # C1-C3 on the truth at a = 2.5: stable
        assert r["loop_max_re_1_s"] < -0.5


def test_perturbed_model_is_the_public_robot_copy_with_provenance(heavy6):
    m = study.perturbed_model(heavy6, inertia=1.1, stiffness=0.9)
    q = heavy6.configuration("outstretched")
    assert m.name == "heavy6-model" and m is not heavy6
    assert dict(m.provenance.sources) == dict(heavy6.provenance.sources) and m.provenance.sources
    assert "x1.1" in m.provenance.assumptions["perturbed"]
    np.testing.assert_allclose(m.link_mass_matrix(q), 1.1 * heavy6.link_mass_matrix(q), rtol=1e-12)
    np.testing.assert_allclose(m.drive.stiffness, 0.9 * heavy6.drive.stiffness)
