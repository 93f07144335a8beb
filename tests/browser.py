"""Headless Chromium for the tests: the system's Debian chromium driven by Playwright.

No browser is downloaded. Where chromium is missing the tests skip with how to
install it, except with CI=true, where they fail instead.
"""

import os
import shutil

import pytest

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-sync",
                 "--disable-background-networking", "--disable-component-update"]  # fmt: skip


def chromium_path():
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if path is None:
        message = "headless Chromium not found: install Debian's package with `apt-get install chromium`"
        if os.environ.get("CI") == "true":
            pytest.fail(message + " (CI=true: browser tests never skip)")
        pytest.skip(message)
    return path


class Browser:
    """A page at a time, collecting console errors."""

    def __init__(self, playwright, executable):
        self.browser = playwright.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)

    def open(self, url, *, viewport=(1200, 900)):
        page = self.browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
        page.console_errors = []
        page.on("console", lambda m: page.console_errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda exc: page.console_errors.append(str(exc)))
        page.goto(url)
        return page

    def close(self):
        self.browser.close()
