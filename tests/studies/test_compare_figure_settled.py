"""User trial 3, F17: Figure 4.10(b) plots ‖TCP − settled‖ about the same settled TCP as the table's settling_mm
(the mean of the log's last 0.1 s), so its data peak is the table's number (it plotted the deviation from the last
sample: every curve went to 0 at the end and Case I peaked at ≈ 3.3 mm against the table's 2.95 mm)."""

import numpy as np
import pytest

from pitom.report.compare import plot_results, settled_deviation
from pitom.studies import compare as C


@pytest.fixture(scope="module")
def case_i():
    st, (res,) = C.run_study(C.StudyOptions(), (C.Case.I,))
    return st, res


def test_figure_4_10b_peaks_at_the_tables_settling(case_i, tmp_path):
    st, res = case_i
    assert res.completed
    t, dev = settled_deviation(res)
    row = res.row()
    assert np.isclose(1e3 * dev.max(), row["settling_mm"], rtol=1e-12, atol=0)
    # the series starts at the stop and spans the whole settle window
    assert t[0] >= 0 and t[0] < 2e-3 and np.isclose(t[-1], C.StudyOptions.settle, atol=2e-3)
    # the deviation from the settled pose is no artefact of the last sample: the end is not pulled to 0 while the
    # TCP rings (its last-0.1-s deviation is of the ringing's size, not zero)
    tail = t >= t[-1] - C.SETTLED_TAIL
    assert dev[tail].max() > 0.1 * dev.max()
    # the old series' peak (about the last sample) is another number: the test would fail on it
    old = np.linalg.norm(res.tcp[res.log.t >= res.cycle_time] - res.tcp[-1], axis=1)
    assert abs(1e3 * old.max() - row["settling_mm"]) > 1e-3
    assert plot_results(st, [res], tmp_path / "r.png").stat().st_size > 0


def test_a_stopped_case_has_no_settled_series(case_i):
    import dataclasses

    _, res = case_i
    t, dev = settled_deviation(dataclasses.replace(res, settled_tcp=None, completed=False))
    assert t.size == dev.size == 0
