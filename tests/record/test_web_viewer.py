"""`vsredund replay FILE.rrd --web`: the Rerun web viewer on 127.0.0.1, checked in a real headless Chromium.

The browser test records case 2b, serves it with `replay --web` in a subprocess, opens the printed address
in Debian's Chromium (software WebGL through SwiftShader) driven by Playwright, and waits until the
screenshot shows the recording: the four feature points' colours of the image view (the recorder's
palette) in quantity, on a page that is no longer the blank loading screen.
"""

from __future__ import annotations

import io
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from vsredund.cli import main
from vsredund.errors import VsredundError
from vsredund.record.rerun.paths import COLORS as _COLORS
from vsredund.record.rerun_web import LOOPBACK, WebAddresses, rerun_recording_problem

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
LOAD_BOUND_S = 180.0  # the wasm viewer needs ~20-30 s on this machine under SwiftShader; a bound, not a test
COLOUR_TOLERANCE = 12  # per channel: anti-aliasing blends the marker edges
MIN_PIXELS_PER_POINT = 50  # each of the 4 points draws a few hundred pixels of its colour (path + marker)


def test_addresses_are_loopback_and_consecutive():
    a = WebAddresses(19000)
    assert (a.web_port, a.grpc_port) == (19000, 19001)
    assert a.proxy_url == "rerun+http://127.0.0.1:19001/proxy"
    assert a.page_url == "http://127.0.0.1:19000/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A19001%2Fproxy"
    assert "ssh -N -L 19000:127.0.0.1:19000 -L 19001:127.0.0.1:19001" in a.banner()


@pytest.mark.parametrize("port", [0, 65535])
def test_ports_out_of_range_are_refused(port):
    with pytest.raises(VsredundError, match=r"--port must be in 1\.\.65534"):
        WebAddresses(port)


def test_replay_refuses_a_file_that_is_not_a_rerun_recording(tmp_path, capsys):
    fake = tmp_path / "metrics.rrd"
    fake.write_bytes(b"RRD\x000003")  # an RRDtool database shares the extension
    assert rerun_recording_problem(fake) is not None
    assert main(["replay", str(fake), "--web"]) == 2
    err = capsys.readouterr().err
    assert f"{fake} is not a Rerun recording" in err and "b'RRD\\x00'" in err


def _free_port_pair() -> int:
    """A port P with P and P + 1 free on the loopback interface (a race is possible but harmless here)."""
    for _ in range(50):
        with socket.socket() as s:
            s.bind((LOOPBACK, 0))
            port = s.getsockname()[1]
        if port < 65535:
            with socket.socket() as s:
                if s.connect_ex((LOOPBACK, port + 1)) != 0:
                    return port
    pytest.fail("no two consecutive free ports found")


def _point_pixels(png: bytes) -> list[int]:
    from PIL import Image

    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int16)
    return [int((np.abs(rgb - np.array(c)).max(axis=-1) <= COLOUR_TOLERANCE).sum()) for c in _COLORS[:4]]


@pytest.mark.slow
def test_web_viewer_draws_the_recording_in_chromium(tmp_path):
    if not CHROMIUM.is_file():
        pytest.skip(f"{CHROMIUM} not found (apt-get install chromium; .ci/run installs it)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")

    rrd = tmp_path / "case2b.rrd"
    assert main(["run", "paper-case2b", "--rerun", str(rrd)]) == 0
    port = _free_port_pair()
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            p for p in (str(Path(__file__).parents[2] / "src"), os.environ.get("PYTHONPATH")) if p
        ),
    }
    server = subprocess.Popen(
        [sys.executable, "-m", "vsredund.cli", "replay", str(rrd), "--web", "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    try:
        assert server.stdout is not None
        banner = server.stdout.readline()
        assert banner.startswith("Rerun web viewer (listening on 127.0.0.1 only): "), banner
        url = banner.split(": ", 1)[1].strip()
        assert url == WebAddresses(port).page_url
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch_persistent_context(
                str(tmp_path / "chromium-profile"),
                executable_path=str(CHROMIUM),
                headless=True,
                args=CHROMIUM_ARGS,
                viewport={"width": 1280, "height": 800},
            )
            try:
                page = browser.new_page()
                page.goto(url, timeout=LOAD_BOUND_S * 1e3)
                deadline = time.monotonic() + LOAD_BOUND_S
                while True:
                    png = page.screenshot()
                    counts = _point_pixels(png)
                    if min(counts) >= MIN_PIXELS_PER_POINT or time.monotonic() > deadline:
                        break
                    time.sleep(2.0)
                (tmp_path / "web-viewer.png").write_bytes(png)
            finally:
                browser.close()
        assert min(counts) >= MIN_PIXELS_PER_POINT, f"point colours {counts}, see {tmp_path / 'web-viewer.png'}"
    finally:
        server.send_signal(signal.SIGTERM)
        server.wait(timeout=30)
    with socket.socket() as s:  # the server went with the command: nothing left listening
        assert s.connect_ex((LOOPBACK, port)) != 0
