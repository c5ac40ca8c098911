"""results/index.html in headless Chromium: every scenario's section and plots are there and load.

The test makes its own small results folder (two quick co-simulations, one passing, one failing a check),
writes the report, then has Chromium (Debian package ``chromium``) dump the DOM after the page's load
event (the report's inline script marks every ``<img>`` with ``data-loaded``) and take a screenshot,
which must not be blank. Deleting one plot must then show up as a broken image: the check can fail.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from bk_loop import loop_scenario, write_loop
from conftest import missing_tool
from frictionfmu.report import write_report
from frictionfmu.runner import run_to_dir
from frictionfmu.scenario import load

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]

RECORD_CHECKS = """
[record]
variables = ["plant.x", "ctrl.u", "ctrl.samples"]
[[checks]]
name = "samples"
kind = "final"
variable = "ctrl.samples"
expected = {samples}
tol = 0
"""


def _chromium() -> str:
    for name in ("chromium", "chromium-browser"):
        exe = shutil.which(name)
        if exe:
            return exe
    missing_tool("chromium is not installed (Debian: apt-get install -y chromium)")


class _Sections(HTMLParser):
    """Scenario sections of the report and the images inside each."""

    def __init__(self) -> None:
        super().__init__()
        self.sections: dict[str, list[dict[str, str]]] = {}
        self.current: str | None = None
        self.body: dict[str, str] = {}

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if tag == "body":
            self.body = a
        if tag == "section" and "scenario" in a.get("class", "").split():
            self.current = a["data-scenario"]
            self.sections[self.current] = []
        if tag == "img" and self.current is not None:
            self.sections[self.current].append(a)

    def handle_endtag(self, tag: str) -> None:
        if tag == "section":
            self.current = None


def _parse(html: str) -> _Sections:
    p = _Sections()
    p.feed(html)
    return p


def _browser(exe: str, page: Path, tmp: Path, *args: str) -> subprocess.CompletedProcess[str]:
    profile = tmp / f"profile-{len(list(tmp.glob('profile-*')))}"
    return subprocess.run([exe, *FLAGS, f"--user-data-dir={profile}", "--virtual-time-budget=10000", *args,
                           page.as_uri()], capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("browser")
    out = root / "results"
    for name, samples in (("browser_pass", 26), ("browser_fail", 3)):
        f = write_loop(root / f"{name}.toml", loop_scenario(f'name = "{name}"\npaper = "browser_test"\nstop = 0.05\n'
                                                            "step = 1e-3", RECORD_CHECKS.format(samples=samples)))
        run_to_dir(load(f), out, say=lambda m: None)
    write_report(out)
    return out


def test_report_sections_and_images_load_in_chromium(results: Path, tmp_path: Path) -> None:
    exe = _chromium()
    page = results / "index.html"
    static = _parse(page.read_text())
    assert set(static.sections) == {"browser_pass", "browser_fail"}
    for name, imgs in static.sections.items():
        assert sorted(i["src"] for i in imgs) == [f"{name}/ctrl.png", f"{name}/plant.png"]
        assert all((results / i["src"]).exists() for i in imgs)

    dom = _browser(exe, page, tmp_path, "--dump-dom")
    assert dom.returncode == 0, dom.stderr[-2000:]
    live = _parse(dom.stdout)
    assert set(live.sections) == set(static.sections)
    n_img = sum(len(v) for v in static.sections.values())
    assert live.body.get("data-images-loaded") == str(n_img), live.body
    assert live.body.get("data-images-broken") == "0"
    assert all(i.get("data-loaded") == "true" for v in live.sections.values() for i in v)
    assert re.search(r'data-scenario="browser_fail"[^>]*data-status="FAIL"', dom.stdout)
    assert re.search(r'data-scenario="browser_pass"[^>]*data-status="PASS"', dom.stdout)

    shot = tmp_path / "report.png"
    r = _browser(exe, page, tmp_path, f"--screenshot={shot}", "--window-size=1200,1600",
                 "--hide-scrollbars")
    assert r.returncode == 0 and shot.exists(), r.stderr[-2000:]
    import matplotlib.image as mpimg

    px = np.asarray(mpimg.imread(shot))[..., :3]
    assert px.shape[0] == 1600 and px.shape[1] == 1200
    dark = np.mean(px.min(axis=-1) < 0.6)  # text, lines and plot curves
    assert px.std() > 0.05 and 0.005 < dark < 0.6, (px.std(), dark)
    # the red FAIL badge and the blue plot curves are on screen
    red = np.mean((px[..., 0] > 0.55) & (px[..., 1] < 0.2) & (px[..., 2] < 0.25))
    blue = np.mean((px[..., 2] > 0.6) & (px[..., 0] < 0.3))
    assert red > 1e-4 and blue > 1e-4, (red, blue)


def test_a_missing_plot_shows_as_broken(results: Path, tmp_path: Path) -> None:
    exe = _chromium()
    copy = tmp_path / "results"
    shutil.copytree(results, copy)
    (copy / "browser_pass" / "plant.png").unlink()
    dom = _browser(exe, copy / "index.html", tmp_path, "--dump-dom")
    assert dom.returncode == 0
    live = _parse(dom.stdout)
    assert live.body.get("data-images-broken") == "1"
    broken = [i["src"] for v in live.sections.values() for i in v if i.get("data-loaded") == "false"]
    assert broken == ["browser_pass/plant.png"]
