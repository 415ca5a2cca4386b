"""HTML to PDF with headless Chromium, which renders MathML natively.

Debian's ``chromium`` package (``make setup`` installs it when missing).
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import tempfile

from cosim.errors import CosimError

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_browser():
    """Path of a Chromium-family browser, or raise CosimError saying how to get one."""
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    raise CosimError("no Chromium found to print the report to PDF: run 'make setup' "
                     "(it installs Debian's chromium) or 'apt-get install chromium'")


def html_to_pdf(html_path, pdf_path, timeout=120):
    """Print ``html_path`` to ``pdf_path`` (A4, no header or footer).

    Raises
    ------
    CosimError
        If the browser is missing, fails, or writes no PDF.
    """
    browser = find_browser()
    url = pathlib.Path(os.path.abspath(html_path)).as_uri()
    with tempfile.TemporaryDirectory(prefix="cosim-chromium-") as profile:
        # A fresh profile per run: concurrent runs do not fight over one, and nothing is read from the user's.
        cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-extensions",
               "--no-first-run", "--no-default-browser-check", f"--user-data-dir={profile}",
               "--no-pdf-header-footer", "--run-all-compositor-stages-before-draw",
               f"--print-to-pdf={os.path.abspath(pdf_path)}", url]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                                  env=dict(os.environ, HOME=profile))
        except subprocess.TimeoutExpired:
            raise CosimError(f"{browser} did not finish printing the report to PDF within {timeout} s") from None
    ok = os.path.isfile(pdf_path) and open(pdf_path, "rb").read(5) == b"%PDF-"
    if proc.returncode != 0 or not ok:
        last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
        raise CosimError(f"{browser} failed to print the report to PDF (exit {proc.returncode}): {last}")
