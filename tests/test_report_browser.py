"""The report page in a real browser: headless Chromium (Debian's ``chromium``) renders index.html.

The page of a ``--quick`` run is screenshotted and its DOM dumped; the page and its embedded figures must
have loaded: every figure an ``<img>`` with a ``data:`` PNG, and a screenshot that is not blank and
holds the figures' colours (a copy of the page without its images, screenshotted the same way, is the
control: it has almost none). Without chromium the tests skip, unless the environment variable CI is
set: then they fail (CI installs chromium, see .ci/run).
"""

import os
import re
import shutil
import subprocess

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from icubkin.report import render  # noqa: E402
from icubkin.report.reproduce import reproduce  # noqa: E402

pytestmark = pytest.mark.slow  # minutes of work in all: kept out of `pytest -m "not slow"`

WINDOW = (1280, 8000)


def _chromium() -> str:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    msg = "chromium is not installed (apt-get install -y chromium)"
    if os.environ.get("CI"):
        pytest.fail(msg + "; CI is set, so this is a failure")
    pytest.skip(msg + "; set CI to make this a failure")


def _run(chromium, profile, *args, timeout=180):
    cmd = [
        chromium,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-dev-shm-usage",
        "--hide-scrollbars",
        f"--user-data-dir={profile}",
        *args,
    ]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)


def _screenshot(chromium, tmp, page, name):
    shot = tmp / f"{name}.png"
    r = _run(
        chromium,
        tmp / f"profile-{name}",
        f"--screenshot={shot}",
        f"--window-size={WINDOW[0]},{WINDOW[1]}",
        page.as_uri(),
    )
    assert shot.exists(), f"chromium wrote no screenshot (rc {r.returncode}): {r.stderr[-800:]}"
    return shot


def _stats(png):
    import matplotlib.image as mpimg

    a = mpimg.imread(png)[..., :3]
    nonwhite = float((a.min(axis=-1) < 0.9).mean())
    saturated = float(((a.max(axis=-1) - a.min(axis=-1)) > 0.35).mean())
    return a.shape, nonwhite, saturated


@pytest.fixture(scope="module")
def browser_run(tmp_path_factory):
    chromium = _chromium()
    tmp = tmp_path_factory.mktemp("browser")
    page = reproduce(tmp / "report", quick=True, progress=False)
    shot = _screenshot(chromium, tmp, page, "page")
    control = tmp / "control.html"
    control.write_text(
        re.sub(r'src="data:image/png;base64,[^"]*"', 'src=""', page.read_text(encoding="utf-8")), encoding="utf-8"
    )
    shot0 = _screenshot(chromium, tmp, control, "control")
    dom = _run(chromium, tmp / "profile-dom", "--dump-dom", page.as_uri())
    keep = os.environ.get("ICUBKIN_SCREENSHOT")  # keep a copy to look at, e.g. ICUBKIN_SCREENSHOT=/tmp/shot.png
    if keep:
        shutil.copy(shot, keep)
    return {"page": page, "shot": shot, "control": shot0, "dom": dom}


def test_screenshot_shows_the_page_and_its_figures(browser_run):
    shape, nonwhite, saturated = _stats(browser_run["shot"])
    assert shape[:2] == (WINDOW[1], WINDOW[0])
    assert nonwhite > 0.05, f"the page looks blank: {nonwhite:.1%} non-white pixels"
    _, nonwhite0, saturated0 = _stats(browser_run["control"])
    # the figures bring the colour: the page without them has a small fraction of it
    assert saturated > 0.01 and saturated > 5 * saturated0, (saturated, saturated0)
    assert nonwhite > nonwhite0


def test_dom_has_every_figure_as_a_data_uri(browser_run):
    r = browser_run["dom"]
    assert r.returncode == 0, r.stderr[-800:]
    dom = r.stdout
    # the figures of this run: every figure of the report, and the MuJoCo section's where it ran
    names = re.findall(r"\]\(figures/(\w+)\.png\)", (browser_run["page"].parent / "report.md").read_text())
    assert set(render.FIGURES) <= set(names) <= set(render.FIGURES + render.OPTIONAL_FIGURES)
    srcs = re.findall(r'<img[^>]*\ssrc="([^"]*)"', dom)
    assert len(srcs) == len(names)
    assert all(s.startswith("data:image/png;base64,") and len(s) > 10_000 for s in srcs)
    for anchor in render.SECTIONS:
        assert f'id="{anchor}"' in dom
    assert np.all([f'id="fig-{n}"' in dom for n in names])
