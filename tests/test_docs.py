"""The documentation site builds with warnings as errors (MkDocs' own check
of internal links and anchors), and its generated pages follow the code: the
command-line reference has every subcommand and option of walktune's parser,
the Python API every object of the package's surface."""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow  # each build takes about 10-20 s


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "PYTHONPATH": str(REPO / "src"), "NO_MKDOCS_2_WARNING": "1"}
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)], cwd=REPO,
                          env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out


def test_a_broken_link_fails_the_strict_build(tmp_path):
    """The check is real: a copy of the docs with one broken link and one broken anchor does not build."""
    import shutil

    shutil.copytree(REPO / "docs", tmp_path / "docs")
    shutil.copy(REPO / "mkdocs.yml", tmp_path / "mkdocs.yml")
    (tmp_path / "src").symlink_to(REPO / "src")
    with open(tmp_path / "docs" / "index.md", "a") as fh:
        fh.write("\n[gone](no-such-page.md) [no anchor](tour.md#no-such-anchor)\n")
    env = {**os.environ, "PYTHONPATH": str(REPO / "src"), "NO_MKDOCS_2_WARNING": "1"}
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "s")],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode != 0
    assert "no-such-page.md" in proc.stderr and "no-such-anchor" in proc.stderr


def test_every_page_of_the_nav_is_built(site):
    import yaml

    nav = yaml.safe_load((REPO / "mkdocs.yml").read_text())["nav"]
    for entry in nav:
        (page,) = entry.values()
        built = site / (page[:-3].removesuffix("index") + "/index.html" if page != "index.md" else "index.html")
        assert built.is_file(), page
    assert (site / "report" / "screenshot.png").is_file()


def test_the_cli_reference_is_the_parser(site):
    from walktune.cli import SUBCOMMANDS, build_parser

    page = (site / "cli" / "index.html").read_text()
    subparsers = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    for name in SUBCOMMANDS:
        assert f'id="walktune-{name}"' in page, name
        for action in subparsers.choices[name]._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            for option in action.option_strings:
                assert f"<code>{option}</code>" in page, (name, option)


def test_the_api_page_has_the_package_surface(site):
    import walktune

    page = (site / "api" / "index.html").read_text()
    for name in walktune._EXPORTS:
        assert re.search(rf'id="walktune{name.lower()}"', page), name
    assert "Write the report of study" in page  # a docstring of walktune.report.page.build_report
