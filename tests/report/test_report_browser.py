"""The report of `pitom run` in a real browser (headless Chromium): it loads without errors, every
figure renders (a non-blank screenshot of its region), and the numbers shown equal the JSON's."""

import html
import json
import re
from pathlib import Path

import numpy as np
import pytest

from browser_support import dump_dom, screenshot
from pitom.cli import main
from run_support import corner_program

PROGRAM = corner_program((0, 0, -1), (0, 1, 0), length=30, speed=200)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    d = tmp_path_factory.mktemp("report")
    (d / "corner.mod").write_text(PROGRAM)
    rc = main(["run", str(d / "corner.mod"), "--out", str(d / "out"), "--json", str(d / "run.json")])
    assert rc == 0
    return d / "out" / "index.html", json.loads((d / "run.json").read_text())


@pytest.fixture(scope="module")
def dom(browser, report):
    return dump_dom(browser, report[0])


def _check(dom):
    m = re.search(r'<div id="page-check"([^>]*)>', dom)
    assert m, "the page's load check did not run"
    return dict(re.findall(r'data-([a-z]+)="([^"]*)"', m.group(1)))


def test_the_page_loads_without_errors(dom):
    chk = _check(dom)
    assert chk.get("done") == "1"
    assert html.unescape(chk["errors"]) == ""
    assert chk["broken"] == ""
    assert int(chk["images"]) == 6


def test_the_error_trap_sees_errors(browser, tmp_path, report):
    """The check above can fail: a page with a script error and a broken image reports both."""
    page = report[0].read_text().replace("</body>", '<script>undefinedFunction();</script></body>', 1)
    page = page.replace('src="data:image/png;base64,', 'src="data:image/png;base64,AAAA', 1)
    bad = tmp_path / "bad.html"
    bad.write_text(page)
    chk = _check(dump_dom(browser, bad))
    assert "undefinedFunction" in html.unescape(chk["errors"])
    assert chk["broken"] != ""


def test_every_figure_renders(browser, report, dom, tmp_path):
    from PIL import Image

    rects = [tuple(float(v) for v in r.split(",")) for r in re.findall(r'<img alt="[^"]*"[^>]*data-rect="([^"]+)"', dom)
             + re.findall(r'data-rect="([^"]+)"[^>]*alt="', dom)]
    assert len(rects) == 6
    height = int(_check(dom)["height"])
    shot = screenshot(browser, report[0], tmp_path / "page.png", 1280, height)
    img = np.asarray(Image.open(shot).convert("L"), dtype=float)
    for x, y, w, h in rects:
        assert w > 200 and h > 150, (x, y, w, h)
        region = img[int(y):int(y + h), int(x):int(x + w)]
        assert region.size > 0
        dark = np.mean(region < 200)  # axes, lines, labels: a blank (white) region has none
        assert 0.01 < dark < 0.9, (x, y, w, h, dark)
        assert region.std() > 10


def test_the_numbers_shown_equal_the_json(dom, report):
    rec = report[1]
    cells = re.findall(r'data-key="([^"]+)" data-value="([^"]*)">([^<]*)<', dom)
    assert len(cells) >= 14
    for key, value, shown in cells:
        node = rec
        for part in key.split("."):
            node = node[int(part)] if part.isdigit() else node[part]
        if value == "null":
            assert node is None and shown.strip() == "–"
            continue
        assert float(value) == node, key  # the page carries the record's value exactly
        digits = len(shown.split(".")[1]) if "." in shown else 0
        scale = 1e3 if key.endswith("planning_time_s") else 1.0
        assert float(shown) == pytest.approx(scale * node, abs=0.51 * 10**-digits), key
