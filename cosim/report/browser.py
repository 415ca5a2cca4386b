"""A page opened in headless Chromium: its DOM after the scripts ran, a screenshot, the console's messages.

For checking the 3D viewer's pages (:mod:`cosim.figures.viewer`) in a real browser (tests, ``make bench``).
WebGL comes from SwiftShader (the CPU renderer Chromium ships), so no GPU or display is needed.
"""

from __future__ import annotations

import html
import json
import os
import pathlib
import re
import subprocess
import tempfile
import time
from dataclasses import dataclass

from cosim.errors import CosimError
from cosim.report.pdf import find_browser

#: What a console line says when a page's script failed or logged an error.
_CONSOLE = re.compile(r":CONSOLE[^\]]*\] \"(.*)\", source: (.*)$")


@dataclass
class PageRun:
    """What one headless load of a page gave.

    Attributes
    ----------
    dom : str
        The document after its scripts ran (``--dump-dom``).
    console : list of str
        Every console message the page logged (Chromium's ``--enable-logging``).
    seconds : float
        Wall time of the browser process, s.
    """

    dom: str
    console: list
    seconds: float

    def state(self, element_id="viewer"):
        """The viewer's state (the JSON it writes into ``#<element_id>-state``), or None if it wrote none."""
        m = re.search(rf'<pre id="{re.escape(element_id)}-state"[^>]*>(.*?)</pre>', self.dom, re.S)
        return json.loads(html.unescape(m.group(1))) if m and m.group(1) else None


def page_url(path, fragment=""):
    """The file:// URL of ``path``, with ``#fragment`` if given."""
    url = pathlib.Path(os.path.abspath(path)).as_uri()
    return f"{url}#{fragment}" if fragment else url


def open_page(url, screenshot=None, window=(1280, 800), timeout=90):
    """Load ``url`` in headless Chromium; dump its DOM once its scripts ran, and with ``screenshot`` write a PNG.

    The DOM is dumped when the page has loaded, the screenshot taken after the
    window took its final size: a page whose layout follows the window may
    differ between the two (the viewer's ``#size=WxH`` fixes its layout).

    Parameters
    ----------
    url : str
    screenshot : str, optional
        PNG path.
    window : (int, int)
        Window size, CSS px (device scale factor 1: one CSS px per screenshot pixel).
    timeout : float
        s.

    Returns
    -------
    PageRun
    """
    browser = find_browser()
    with tempfile.TemporaryDirectory(prefix="cosim-chromium-") as profile:
        cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
               "--use-angle=swiftshader", "--disable-extensions", "--no-first-run", "--no-default-browser-check",
               f"--user-data-dir={profile}", f"--window-size={window[0]},{window[1]}",
               "--force-device-scale-factor=1", "--hide-scrollbars", "--enable-logging=stderr", "--v=0"]
        cmd += ["--dump-dom"] + ([f"--screenshot={os.path.abspath(screenshot)}"] if screenshot else [])
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd + [url], capture_output=True, text=True, timeout=timeout,
                                  env=dict(os.environ, HOME=profile))
        except subprocess.TimeoutExpired:
            raise CosimError(f"{browser} did not load {url} within {timeout} s") from None
        seconds = time.perf_counter() - t0
    if proc.returncode != 0 or (screenshot and not os.path.isfile(screenshot)):
        last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
        raise CosimError(f"{browser} failed to load {url} (exit {proc.returncode}): {last}")
    console = [m.group(1) for m in map(_CONSOLE.search, proc.stderr.splitlines()) if m]
    return PageRun(proc.stdout, console, seconds)


def console_errors(run):
    """The console messages of ``run`` that report an error (an uncaught exception or ``console.error``)."""
    return [line for line in run.console if re.search(r"uncaught|error", line, re.I)]
