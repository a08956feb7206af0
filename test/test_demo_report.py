"""The demo's HTML report (summary + plots) renders in headless Chromium (Debian's package).

``make test`` installs Debian's ``chromium`` when it is missing (root or sudo); without it the
test skips and says so.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hrc_bringup.run_report import report_html

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _plots(out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for name in ("distance", "joints"):
        fig, ax = plt.subplots(figsize=(6, 3))
        t = np.linspace(0, 10, 200)
        ax.plot(t, np.sin(t), lw=2)
        ax.set_title(name)
        p = out / f"{name}.png"
        fig.savefig(p, dpi=80)
        plt.close(fig)
        paths.append(p)
    return paths


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed "
                    "(make test installs it: apt-get install chromium)")  # fmt: skip
def test_the_demo_report_renders_in_headless_chromium(tmp_path):
    from PIL import Image

    summary = {"goal_reached": 1.0, "min_separation_m": 0.06, "command_rate_hz": 30.0}
    page = report_html(summary, _plots(tmp_path), tmp_path, "hrc demo: clikfr, shield off",
                       "PASS: goal reached True")  # fmt: skip
    base = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
            "--allow-file-access-from-files"]  # fmt: skip
    shot = tmp_path / "shot.png"
    r = subprocess.run([*base, f"--screenshot={shot}", "--window-size=900,1400", page.as_uri()],
                       capture_output=True, text=True, timeout=120)  # fmt: skip
    assert shot.exists(), r.stderr[-2000:]
    img = np.asarray(Image.open(shot).convert("RGB"), float)
    assert img.shape[:2] == (1400, 900)
    assert img.std() > 10  # not blank
    # The plots drew: matplotlib's blue line (#1f77b4) is on the page, not just text.
    blue = np.abs(img - [31, 119, 180]).max(axis=2) < 40
    assert blue.sum() > 500, blue.sum()
    dom = subprocess.run([*base, "--dump-dom", page.as_uri()], capture_output=True, text=True,
                         timeout=120).stdout  # fmt: skip
    assert "<title>hrc demo: clikfr, shield off</title>" in dom
    assert dom.count("<img") == 2 and "min_separation_m" in dom and "PASS" in dom
