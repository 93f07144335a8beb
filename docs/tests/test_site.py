"""The built manual in headless Chromium: pages load with their figures, search answers, nothing is fetched.

Run by ``make docs`` after the build (``docs/_build/html``); it uses the test suite's browser (the system's
Chromium through Playwright, never a downloaded one).
"""

import re
from pathlib import Path

import pytest

from browser import Browser, chromium_path

SITE = Path(__file__).resolve().parents[1] / "_build" / "html"
#: Pages a reader lands on: the front, a guide, the gallery and an example with its figure, the references.
PAGES = ("index.html", "guides/exercise.html", "guides/teaching.html", "auto_examples/index.html",
         "auto_examples/plot_exercise.html", "auto_examples/plot_monte_carlo.html", "reference/api.html",
         "reference/formats.html", "reference/cli.html", "checks.html")  # fmt: skip
#: A reference to anything beyond the page's own folder tree: a CDN script, a web font, a remote stylesheet.
REMOTE = re.compile(r"""(?:src|href)\s*=\s*["'](?:https?:)?//[^"']+["'][^>]*>|@import\s+url\(\s*["']?https?:""")


@pytest.fixture(scope="module")
def browser():
    if not (SITE / "index.html").is_file():
        pytest.fail(f"{SITE} has no index.html: build the manual first (make docs)")
    from playwright.sync_api import sync_playwright

    executable = chromium_path()
    with sync_playwright() as playwright:
        b = Browser(playwright, executable)
        yield b
        b.close()


def _open(browser, page_name, *, query=""):
    page = browser.open((SITE / page_name).as_uri() + query)
    page.remote_requests = []
    return page


@pytest.mark.parametrize("name", PAGES)
def test_a_page_loads_with_every_image_and_no_error(browser, name):
    requests = []
    page = browser.browser.new_page(viewport={"width": 1200, "height": 900})
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.on("request", lambda r: requests.append(r.url))
    page.goto((SITE / name).as_uri())
    page.wait_for_load_state("load")
    images = page.eval_on_selector_all("img", "imgs => imgs.map(i => [i.src, i.complete && i.naturalWidth > 0])")
    assert not errors, errors
    assert all(ok for _, ok in images), [src for src, ok in images if not ok]
    remote = [u for u in requests if not u.startswith(("file:", "data:", "blob:"))]
    assert not remote, f"{name} fetched {remote}"
    assert page.title().endswith("rrarm " + page.evaluate("DOCUMENTATION_OPTIONS.VERSION"))
    if name.startswith("auto_examples/plot_"):
        assert images, "an executed example shows its figure"
    page.close()


def test_the_search_page_answers(browser):
    page = _open(browser, "search.html", query="?q=settling+time")
    # Sphinx lists the results one by one, 5 ms apart, then says it has finished: read them all, not the first.
    page.wait_for_function(
        "() => (document.querySelector('#search-results .search-summary') || {}).innerText"
        "?.startsWith('Search finished')",
        timeout=15000,
    )
    titles = page.eval_on_selector_all("#search-results ul.search li a", "links => links.map(a => a.textContent)")
    assert any("predicted_settling_time" in t for t in titles), titles
    assert any("verdict" in t.lower() for t in titles), titles
    page.close()


def test_no_page_refers_to_anything_remote():
    files = [*SITE.rglob("*.html"), *SITE.rglob("*.css"), *SITE.rglob("*.js")]
    assert len(files) > 30
    offenders = {str(f.relative_to(SITE)): REMOTE.findall(f.read_text(errors="replace"))
                 for f in files if REMOTE.search(f.read_text(errors="replace"))}
    # Outbound links for a reader to click (<a href="https://...">) are fine; nothing the page loads by itself is.
    loads = {name: [m for m in found if not re.match(r"""href\s*=\s*["']https?://[^"']+["'][^>]*>""", m)
                    or "stylesheet" in m or "preload" in m]
             for name, found in offenders.items()}
    assert not any(loads.values()), {k: v for k, v in loads.items() if v}


def test_the_api_page_documents_every_public_name(browser):
    import rrarm

    page = _open(browser, "reference/api.html")
    ids = set(page.eval_on_selector_all("dt[id]", "dts => dts.map(d => d.id)"))
    missing = {f"rrarm.{n}" for n in rrarm.__all__ if n != "__version__"} - ids
    assert not missing, missing
    page.close()
