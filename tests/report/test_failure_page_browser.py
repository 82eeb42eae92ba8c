"""The page `pitom run` writes when a run fails after its plans (usertrial2 D5), in a real browser: it loads without
script errors, shows the error and the planned motion time as the JSON holds them, and is not blank."""

import html
import json
import re

import numpy as np
import pytest

import pitom.job.pipeline as pipeline
from browser_support import dump_dom, screenshot
from pitom.cli import main
from pitom.errors import PitomError
from run_support import corner_program


@pytest.fixture(scope="module")
def failed(tmp_path_factory):
    d = tmp_path_factory.mktemp("failed")
    (d / "corner.mod").write_text(corner_program((0, 0, -1), (0, 1, 0), length=30, speed=200))

    def no_filter(run, robot, scheme, options, progress=None):
        raise PitomError("--prefilter auto: no double SMA up to 300 ms keeps <the test's> vibration below 0.1 mm")

    mp = pytest.MonkeyPatch()
    mp.setattr(pipeline, "auto_prefilter", no_filter)
    try:
        rc = main(["run", str(d / "corner.mod"), "--prefilter", "auto", "--out", str(d / "out"),
                   "--json", str(d / "run.json")])
    finally:
        mp.undo()
    assert rc == 2
    return d / "out" / "index.html", json.loads((d / "run.json").read_text())


def test_the_failure_page_shows_the_error_and_the_plans(browser, failed, tmp_path):
    from PIL import Image

    page, rec = failed
    dom = dump_dom(browser, page)
    chk = dict(re.findall(r'data-([a-z]+)="([^"]*)"', re.search(r'<div id="page-check"([^>]*)>', dom).group(1)))
    assert chk.get("done") == "1" and html.unescape(chk["errors"]) == ""
    err = re.search(r'<p class="stop" id="error">(.*?)</p>', dom, re.S)
    assert err and html.unescape(err.group(1)) == rec["error"]  # (the browser's text, escaped once: '<the test's>')
    shown = re.search(r'data-key="runs\.0\.motion_time_s" data-value="([^"]+)">([^<]+)<', dom)
    assert float(shown.group(1)) == rec["runs"][0]["motion_time_s"]
    assert abs(float(shown.group(2)) - rec["runs"][0]["motion_time_s"]) <= 5e-4
    shot = screenshot(browser, page, tmp_path / "failed.png", 1000, 600)
    img = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert 0.002 < np.mean(img < 200) < 0.5  # text on a white page: neither blank nor a black box
