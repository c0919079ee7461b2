"""report.html opened in Debian's headless Chromium from disk: it renders, without console
errors, with the expected sections."""

from __future__ import annotations

import re
import shutil
import struct
import subprocess
from pathlib import Path

import pytest
from synthetic_results import build_results

from comparisons.report import write_reports

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--no-first-run", "--disable-sync",
         "--enable-logging=stderr", "--v=0"]
SECTIONS = ("accuracy", "accuracy-table", "summary", "summary-matrix", "pair-matrix",
            "problems", "case-elastic_impact",
            "native-elastic_impact", "plots-elastic_impact", "scene-elastic_impact",
            "checks-elastic_impact", "runs-elastic_impact", "case-restitution_drop",
            "plots-restitution_drop", "case-friction_slope", "case-bonded_beam_break")

pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(not Path(CHROMIUM).exists(),
                                 reason="needs Debian's chromium (apt-get install chromium)")]


def _chromium(args: list[str], profile: Path) -> subprocess.CompletedProcess:
    return subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args],
                          capture_output=True, text=True, timeout=120,
                          stdin=subprocess.DEVNULL)


def _console_errors(stderr: str) -> list[str]:
    """Console lines Chromium logged (the report has no script, so any is a problem)."""
    return [ln for ln in stderr.splitlines() if ":CONSOLE" in ln or "Uncaught" in ln]


def test_the_console_scan_sees_a_script_error(tmp_path):
    page = tmp_path / "bad.html"
    page.write_text('<p id="x">x</p><script>throw new Error("kaboom")</script>')
    proc = _chromium(["--dump-dom", page.as_uri()], tmp_path / "profile")
    assert any("kaboom" in ln for ln in _console_errors(proc.stderr))


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("browser") / "results"
    return write_reports(out, build_results(out, disagree=True), ["html"])


def test_report_renders_its_sections_in_headless_chromium(report, tmp_path):
    proc = _chromium(["--dump-dom", report.resolve().as_uri()], tmp_path / "profile")
    assert proc.returncode == 0, proc.stderr[-2000:]
    dom = proc.stdout
    for sid in SECTIONS:
        assert re.search(rf'id="{sid}"', dom), sid
    assert dom.count("<img") >= 8
    assert not _console_errors(proc.stderr), _console_errors(proc.stderr)


def test_report_screenshot_is_a_real_picture(report, tmp_path):
    shot = tmp_path / "report.png"
    proc = _chromium([f"--screenshot={shot}", "--window-size=1400,2000",
                      report.resolve().as_uri()], tmp_path / "profile")
    assert proc.returncode == 0, proc.stderr[-2000:]
    data = shot.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])
    assert (width, height) == (1400, 2000)
    assert len(data) > 50_000  # a blank page compresses to a few kB
    from PIL import Image

    colours = Image.open(shot).convert("RGB").getcolors(maxcolors=1 << 20)
    assert colours is not None and len(colours) > 200
    assert not _console_errors(proc.stderr), _console_errors(proc.stderr)


#: Written by the probe into the copy's <body>: each element's top edge in CSS px and the
#: viewport, as Chromium laid the page out.
PROBE = """<script>
const edge = id => Math.round(document.getElementById(id).getBoundingClientRect().top);
document.body.dataset.tops = [edge("accuracy-table"), edge("accuracy-restitution_drop"),
  edge("summary-matrix"), window.innerWidth].join(",");
</script>"""


def test_the_accuracy_table_is_on_the_first_screen(report, tmp_path):
    """At 1280 × 900 the accuracy table starts on the first screen and reaches the second
    case; the matrix comes after it. Measured on a copy of the page with a probe script (the
    report itself has none)."""
    page = tmp_path / "probe.html"
    page.write_text(report.read_text().replace("</body>", PROBE + "</body>"))
    proc = _chromium(["--window-size=1280,900", "--dump-dom", page.as_uri()],
                     tmp_path / "profile")
    assert proc.returncode == 0, proc.stderr[-2000:]
    tops = re.search(r'data-tops="(-?\d+),(-?\d+),(-?\d+),(\d+)"', proc.stdout)
    assert tops, proc.stdout[-2000:]
    table, restitution, matrix, width = (int(x) for x in tops.groups())
    assert width == 1280
    assert 0 < table < restitution < 900 and restitution < matrix
