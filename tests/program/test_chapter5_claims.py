"""The Chapter 5 claims (Section 5.5): the proposed scheme leaves the path less near the waypoints,
needs a shorter pre-filter (`--prefilter auto`), and the path deviation grows with speed and with
the filter's size (4.1.2). Fast versions on an ensemble of short corner programs at one or two
speeds; the full experiment (chapter5 at 100, 500, 1000 mm/s) is marked slow. Margins: from the
measured ratios recorded in docs/programs.md."""

import pytest

import pitom
from pitom.job import RunOptions, run_job
from pitom.job.pipeline import SCHEMES, simulate
from pitom.program import load_program, parse_program
from run_support import corner_program



def corner(d1, d2, zone=10, speed=200):
    """The corner program of run_support, parsed."""
    return parse_program(corner_program(d1, d2, zone=zone, speed=speed), "corner.mod")


ENSEMBLE = [((0, 0, -1), (0, 1, 0)), ((0, 1, 0), (0, 0, -1)), ((1, 0, 0), (0, 1, 0))]


@pytest.fixture(scope="module")
def robot():
    return pitom.load_robot("puma560")


def _metric(result, scheme, key, run=0):
    case = next(c for c in result.runs[run].cases if c.scheme.name == scheme)
    assert case.completed, case.stop_message
    return case.metrics[key]


def test_proposed_leaves_the_path_less_at_the_corners(robot):
    """Measured ratios proposed / conventional of the corner deviation at 200 mm/s: 0.27-0.36 over
    the ensemble (docs/programs.md); asserted < 0.6 for each."""
    for d1, d2 in ENSEMBLE:
        res = run_job(corner(d1, d2), robot, RunOptions())
        conv = _metric(res, "conventional", "path_dev_corner_mm")
        prop = _metric(res, "proposed", "path_dev_corner_mm")
        assert prop < 0.6 * conv, (d1, d2, prop, conv)


def test_path_deviation_grows_with_speed_and_filter_size(robot):
    """One corner: the conventional scheme's deviation at 300 mm/s is 6.3 times that at 100 mm/s
    (asserted > 2); the proposed scheme (which tracks without vibrating, so the filter's distortion
    shows) deviates 6.0 times more behind a 240 ms filter than behind its 80 ms one (asserted > 2)."""
    res = run_job(corner(*ENSEMBLE[0]), robot, RunOptions(schemes=("conventional",), speeds=(0.1, 0.3)))
    slow, fast = (_metric(res, "conventional", "path_dev_corner_mm", k) for k in (0, 1))
    assert fast > 2.0 * slow
    run = res.runs[1]
    small, large = (simulate(run, robot, SCHEMES["proposed"], w, res.options).metrics["path_dev_corner_mm"]
                    for w in ((0.05, 0.03), (0.150, 0.090)))
    assert large > 2.0 * small


def test_auto_prefilter_is_shorter_for_the_proposed_scheme(robot):
    res = run_job(corner(*ENSEMBLE[0], speed=300), robot, RunOptions(prefilter="auto"))
    conv, prop = res.prefilter["conventional"], res.prefilter["proposed"]
    assert prop["total_s"] < conv["total_s"]
    for p in (conv, prop):
        assert p["vibration_mm"] < p["threshold_mm"]
        # the smallest: every shorter candidate tried failed the threshold (or stopped)
        assert all(v is None or v >= p["threshold_mm"] for t, v in p["tried"][:-1])
        assert p["tried"][-1][0] == p["total_s"]


@pytest.mark.slow
def test_the_chapter5_experiment(robot):
    """Table 5.3 in full: chapter5 at 100, 500, 1000 mm/s, both schemes, then --prefilter auto."""
    prog = load_program("chapter5")
    res = run_job(prog, robot, RunOptions(speeds=(0.1, 0.5, 1.0)))
    conv = [_metric(res, "conventional", "path_dev_corner_mm", k) for k in range(3)]
    prop = [_metric(res, "proposed", "path_dev_corner_mm", k) for k in range(3)]
    for c, p in zip(conv, prop):
        assert p < 0.6 * c
    assert conv[0] < conv[1] < conv[2] and prop[0] < prop[2]
    auto = run_job(prog, robot, RunOptions(speeds=(1.0,), prefilter="auto"))
    assert auto.prefilter["proposed"]["total_s"] < auto.prefilter["conventional"]["total_s"]
