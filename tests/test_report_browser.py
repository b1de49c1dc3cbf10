"""The report of a small real study, opened in a real browser: Debian's
headless Chromium (installed by .ci/run; never a browser download), driven
by playwright over the DevTools protocol, with the network off.

Checked: no JavaScript error or failed load in the console, no request
other than the page's own file and its data: URLs (and a proxy that leads
nowhere, so a request out would fail loudly), no http(s) URL in the page
outside plotly's bundle, every plot rendered (an SVG with drawn paths, of
non-zero size), the animation decoded (naturalWidth > 0), and a screenshot
that is not blank.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from walktune.config import repo_configs_dir

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--proxy-server=127.0.0.1:9", "--proxy-bypass-list=<-loopback>"]

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian's chromium is not installed (.ci/run installs it:"
                                                     " apt-get install chromium)"),
]

_PLOTS = """() => Array.from(document.querySelectorAll('div.plot')).map(d => {
    const g = d.querySelector('.plotly-graph-div'), svg = d.querySelector('svg.main-svg');
    const r = svg ? svg.getBoundingClientRect() : {width: 0, height: 0};
    return {id: g ? g.id : null, svg: !!svg, paths: svg ? svg.querySelectorAll('path').length : 0,
            width: r.width, height: r.height};
})"""
_RENDERED = "() => Array.from(document.querySelectorAll('div.plot')).every(d => d.querySelector('svg.main-svg'))"
_LINKS = """() => Array.from(document.querySelectorAll('[src], [href]'))
    .map(e => e.getAttribute('src') || e.getAttribute('href')).filter(u => /^https?:/i.test(u))"""


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    """A 3-trial real study of the quick start's space, 2 s walks, and its report (`walktune tune --report`)."""
    tmp = tmp_path_factory.mktemp("browser")
    data = yaml.safe_load((repo_configs_dir().parent / "studies" / "quickstart.yaml").read_text())
    data.update(name="browser", base_gains=str(repo_configs_dir() / "gains" / "table2.yaml"), n_trials=3,
                scenarios=[{"initial": "fig4", "duration": 2}],
                constraints={"target_speed": {"value": 0.6, "tol": 0.3}, "survival_time": {"min": 1.0}})
    study = tmp / "browser.yaml"
    study.write_text(yaml.safe_dump(data, sort_keys=False))
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    proc = subprocess.run([sys.executable, "-c", "import sys; from walktune.cli import main; sys.exit(main())",
                           "tune", str(study), "--storage", str(tmp / "s.log"), "--report", str(tmp / "out")],
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"report browser: (\d+)/\1 parts", proc.stderr), proc.stderr  # progress, piped: lines
    return tmp / "out" / "report.html"


def test_the_report_references_nothing_on_the_network(report):
    page = report.read_text()
    outside_scripts = re.sub(r"<script.*?</script>", "", page, flags=re.S)
    assert not re.findall(r"https?://", outside_scripts)
    assert page.count("<script") >= 5  # plotly's bundle, then one per plot


def _open(report: Path, tmp_path: Path) -> dict:
    """Open `report` in headless Chromium with the network off; what the page did and shows."""
    from playwright.sync_api import sync_playwright

    messages, requests, failed = [], [], []
    with sync_playwright() as pw:
        browser = pw.chromium.launch_persistent_context(
            str(tmp_path / "profile"), executable_path=str(CHROMIUM), headless=True, args=ARGS,
            viewport={"width": 1200, "height": 900})
        try:
            page = browser.new_page()
            page.on("console", lambda m: messages.append((m.type, m.text)))
            page.on("pageerror", lambda e: messages.append(("pageerror", str(e))))
            page.on("request", lambda r: requests.append(r.url))
            page.on("requestfailed", lambda r: failed.append(r.url))
            page.goto(report.as_uri(), wait_until="load")
            page.wait_for_function(_RENDERED, timeout=60_000)
            page.wait_for_function("() => Array.from(document.images).every(i => i.complete)", timeout=60_000)
            got = {"plots": page.evaluate(_PLOTS), "links": page.evaluate(_LINKS),
                   "images": page.evaluate("() => Array.from(document.images).map(i => [i.id, i.naturalWidth,"
                                           " i.naturalHeight])")}
            page.screenshot(path=str(tmp_path / "report.png"), full_page=True)
        finally:
            browser.close()
    errors = [m for m in messages if m[0] in ("error", "pageerror")]
    return {**got, "errors": errors, "failed": failed, "requests": requests, "shot": tmp_path / "report.png"}


def _check_common(got: dict) -> None:
    assert not got["errors"], got["errors"]
    assert not got["failed"], got["failed"]
    assert {u.split(":", 1)[0] for u in got["requests"]} <= {"file", "data"}, got["requests"]
    assert not got["links"], got["links"]
    assert got["plots"]
    for p in got["plots"]:
        assert p["svg"] and p["paths"] > 5 and p["width"] > 100 and p["height"] > 100, p


def test_the_report_renders_in_headless_chromium(report, tmp_path):
    got = _open(report, tmp_path)
    _check_common(got)
    plots, images, shot = got["plots"], got["images"], got["shot"]
    ids = [p["id"] for p in plots]
    assert ids[:4] == ["plot-0", "plot-1", "plot-2", "plot-3"] and "floquet-0" in ids, plots
    assert images and all(w > 0 and h > 0 for _, w, h in images), images
    assert any(i == "animation-0" for i, _, _ in images)

    from PIL import Image

    with Image.open(shot) as im:
        assert im.width == 1200 and im.height > 2000
        colours = im.convert("L").resize((60, 200)).getcolors(maxcolors=100_000)
        assert len(colours) > 20  # text, plots and the animation, not a blank page


@pytest.mark.slow  # about 6 s in the full run
def test_a_multi_objective_report_renders_in_headless_chromium(tmp_path):
    """Two objectives (the fake rollout, a real process: walktune.testing.cli): the Pareto front, the
    hypervolume history and the per-objective plots all render."""
    from walktune.testing.processes import CLI

    data = yaml.safe_load((repo_configs_dir().parent / "studies" / "quickstart.yaml").read_text())
    data.update(name="multi", base_gains=str(repo_configs_dir() / "gains" / "table2.yaml"), n_trials=10,
                objectives=[{"minimize": "cot"}, {"maximize": "speed"}], sampler={"name": "nsga2",
                                                                                 "population_size": 4})
    study = tmp_path / "multi.yaml"
    study.write_text(yaml.safe_dump(data, sort_keys=False))
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    proc = subprocess.run([sys.executable, "-c", CLI, "tune", str(study), "--storage", str(tmp_path / "s.log"),
                           "--no-progress", "--report", str(tmp_path / "out")],
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr
    got = _open(tmp_path / "out" / "report.html", tmp_path)
    _check_common(got)
    assert len(got["plots"]) == 8  # Pareto front, hypervolume history, 3 per objective
