"""The documentation site as a reader gets it: built from the committed notebooks, read in Chromium.

One build per module (bootstrap's `docs` command: any Sphinx warning fails it) into a
temporary folder. Chromium then opens the site over file://, starts at its root, follows
the "next" links through every page and records what each page shows; the tests below
check those records. Every request the pages make goes through a gate: anything not on
this machine is refused, recorded and fails the test. Two small builds show that the
warnings the site relies on (a notebook left out of the toctree, a broken reference)
really fail a build.

The browser tests skip where Chromium or Playwright is missing, unless
LART_REQUIRE_BROWSER=1 (as tests/test_browser.py).
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import CHROMIUM, CHROMIUM_FLAGS, require_browser

import bootstrap
import data_gen
import lart_mini

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb"))
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
LOCAL = ("file://", "http://127.0.0.1", "data:", "blob:", "about:")


def _build(source: Path, out: Path) -> subprocess.CompletedProcess:
    cmd = [str(c) for c in bootstrap.docs_command(out, python=Path(sys.executable), source=source)]
    return subprocess.run([*cmd, "-q"], cwd=source, capture_output=True, text=True, timeout=600)


def _outputs(notebook: Path) -> list[dict]:
    cells = json.loads(notebook.read_text())["cells"]
    return [o.get("data", {}) for c in cells if c["cell_type"] == "code" for o in c["outputs"]]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site") / "html"
    done = _build(ROOT, out)
    assert done.returncode == 0, f"the site does not build cleanly:\n{done.stderr[-4000:]}"
    return out


def test_the_site_builds_with_no_warning(site):
    assert (site / "index.html").exists() and (site / "docs" / "index.html").exists()


PAGE = """async () => {
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) await MathJax.startup.promise;
  await document.fonts.ready;
  const main = document.querySelector('article');
  const next = document.querySelector('a.next-page');
  return {
    h1: (main.querySelector('h1') || {textContent: ''}).textContent.replace(/[#\\u00b6]/g, '').trim(),
    text: main.innerText,
    images: main.querySelectorAll('img').length,
    broken: [...document.images].filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src),
    notes: main.querySelectorAll('.lart-widget-note').length,
    widget_views: document.querySelectorAll('script[type="application/vnd.jupyter.widget-view+json"]').length,
    math: main.querySelectorAll('.math').length,
    typeset: main.querySelectorAll('mjx-container').length,
    ids: [...main.querySelectorAll('dt.sig[id]')].map(d => d.id),
    sidebar: [...document.querySelectorAll('.sidebar-tree a.reference')].map(a => a.href),
    next: next ? next.href : null,
  };
}"""


def _relative(site: Path, url: str) -> str:
    return Path(url.removeprefix("file://").split("#")[0]).relative_to(site).as_posix()


@pytest.fixture(scope="module")
def reading(site):
    """Every page in reading order, as {path relative to the site: what it shows}, plus what went wrong."""
    require_browser()
    from playwright.sync_api import sync_playwright

    outside, errors, pages = [], [], {}

    def gate(route):
        if route.request.url.startswith(LOCAL):
            route.continue_()
        else:
            outside.append(route.request.url)
            route.abort()

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS, headless=True)
        context = browser.new_context(viewport={"width": 1280, "height": 900})
        context.route("**/*", gate)
        page = context.new_page()
        page.on("pageerror", lambda e: errors.append(f"{page.url}: {e}"))
        page.on("console", lambda m: m.type == "error" and errors.append(f"{page.url}: {m.text}"))
        page.goto((site / "index.html").as_uri())
        page.wait_for_url("**/docs/index.html")  # the root forwards to the landing page
        while True:
            page.wait_for_load_state("load")
            record = page.evaluate(PAGE)
            record["sidebar"] = [_relative(site, href) for href in record["sidebar"]]
            pages[_relative(site, page.url)] = record
            if not record["next"] or len(pages) > 50:
                break
            page.locator("a.next-page").first.click()  # as a reader moves on
            page.wait_for_url(record["next"])
        browser.close()
    return pages, outside, errors


def _notebook_pages(pages):
    return [p for p in pages if p.startswith("notebooks/")]


def test_the_landing_page_is_the_readme(reading):
    pages, _, _ = reading
    landing = pages["docs/index.html"]
    assert landing["h1"] == "lart_mini"
    text = " ".join(landing["text"].split())
    assert "teaching re-interpretation of LART" in text and "not a reproduction" in text
    readme = (ROOT / "README.md").read_text()
    shipped = next(line for line in readme.splitlines() if line.startswith("| LART, shipped"))
    for cell in filter(None, (c.strip().strip("`") for c in shipped.split("|"))):
        assert cell in text, f"the README's release figure {cell!r} is not on the landing page"
    assert landing["images"] >= 1 and not landing["broken"]  # the README's kick GIF


def test_the_navigation_reaches_every_notebook_in_order(reading):
    pages, _, _ = reading
    expected = [f"notebooks/{nb.stem}.html" for nb in NOTEBOOKS]
    assert len(expected) == 14
    assert _notebook_pages(pages) == expected, "following 'next' from the landing page"
    sidebar = pages["docs/index.html"]["sidebar"]
    assert [p for p in sidebar if p.startswith("notebooks/")] == expected, "the landing page's sidebar"
    for path in expected:
        assert pages[path]["h1"], f"{path} has no title"


def test_every_figure_is_on_its_page_and_loads(reading):
    pages, _, _ = reading
    broken = {path: page["broken"] for path, page in pages.items() if page["broken"]}
    assert not broken, f"images that did not load: {broken}"
    for nb in NOTEBOOKS:
        stills = sum(1 for data in _outputs(nb) if WIDGET_VIEW not in data and ("image/png" in data or "image/gif" in data))
        shown = pages[f"notebooks/{nb.stem}.html"]["images"]
        assert shown >= stills, f"{nb.name}: {stills} figures in the notebook, {shown} on its page"


def test_each_widget_output_is_a_note_pointing_to_the_tutorial(reading):
    pages, _, _ = reading
    with_widgets = 0
    for nb in NOTEBOOKS:
        page = pages[f"notebooks/{nb.stem}.html"]
        widgets = sum(WIDGET_VIEW in data for data in _outputs(nb))
        with_widgets += widgets > 0
        assert page["notes"] == widgets, f"{nb.name}: {widgets} widget outputs, {page['notes']} notes"
        assert page["widget_views"] == 0
        if widgets:
            assert "run this notebook (python3 bootstrap.py tutorial) to use it" in page["text"]
    assert with_widgets, "no notebook has a widget output: this test checks nothing"


def test_the_math_is_typeset_offline(reading):
    pages, _, _ = reading
    untypeset = [path for path, page in pages.items() if page["math"] and not page["typeset"]]
    assert not untypeset
    assert any(page["typeset"] for page in pages.values())


def test_the_api_pages_list_the_public_names(reading):
    pages, _, _ = reading
    for package in (lart_mini, data_gen):
        ids = set(pages[f"docs/api/{package.__name__}.html"]["ids"])
        # classes and functions by autodoc; the constants, which carry no docstring of their
        # own, by the page's "Constants" section
        missing = [n for n in package.__all__ if f"{package.__name__}.{n}" not in ids]
        assert not missing, f"{package.__name__}: not on its API page: {missing}"
    assert {"lart_mini.LART", "lart_mini.transfer", "lart_mini.load_pretrained"} <= set(
        pages["docs/api/lart_mini.html"]["ids"])
    assert "data_gen.TripletConfig" in pages["docs/api/data_gen.html"]["ids"]


def test_nothing_leaves_the_machine_and_nothing_fails(reading):
    pages, outside, errors = reading
    assert len(pages) >= len(NOTEBOOKS) + 3
    assert not outside, f"requests to the outside: {sorted(set(outside))}"
    assert not errors, errors


# -- the build's own checks ----------------------------------------------------------------

def _probe_tree(tmp_path: Path, index: str) -> Path:
    """A tiny site with the real configuration: two notebooks and the given landing page."""
    shutil.copytree(ROOT / "docs", tmp_path / "docs", ignore=shutil.ignore_patterns("_build", "api"))
    (tmp_path / "notebooks").mkdir()
    for name in ("06_losses.ipynb", "07_assembled.ipynb"):
        shutil.copy(ROOT / "notebooks" / name, tmp_path / "notebooks" / name)
    (tmp_path / "docs" / "index.md").write_text(index)
    return tmp_path


def test_a_notebook_left_out_of_the_toctree_fails_the_build(tmp_path):
    tree = _probe_tree(tmp_path, "# Probe\n\n```{toctree}\n/notebooks/07_assembled\n```\n")
    done = _build(tree, tmp_path / "out")
    assert done.returncode != 0
    assert re.search(r"06_losses.*isn't included in any toctree", done.stderr), done.stderr[-2000:]


def test_a_broken_reference_fails_the_build(tmp_path):
    index = ("# Probe\n\nSee [a page](no_such_page.md) and {ref}`no-such-label`.\n\n"
             "```{toctree}\n/notebooks/06_losses\n/notebooks/07_assembled\n```\n")
    done = _build(_probe_tree(tmp_path, index), tmp_path / "out")
    assert done.returncode != 0
    assert "no_such_page" in done.stderr and "undefined label: 'no-such-label'" in done.stderr, done.stderr[-2000:]
