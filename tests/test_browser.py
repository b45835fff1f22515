"""The widget notebooks in a real browser: JupyterLab on localhost, Debian's Chromium, Playwright.

For each notebook that shows a sequence player: run its cells in JupyterLab up to and
including the first player's, then check that no widget model failed to load, that the 3-D
canvas shows a mesh, and that moving the frame slider changes the rendered frame. The cells
after it are left to nbval, which executes every cell of every notebook: running them here
too doubled notebook 09's minutes of CI and checked nothing about the front end. WebGL runs
on SwiftShader (no GPU); the renderer string is asserted so a Chromium without that fallback
fails loudly.

Skipped where Chromium or Playwright is missing, unless LART_REQUIRE_BROWSER=1 (CI sets it),
which turns the skip into a failure. Screenshots go to screenshots/ (git-ignored).
"""
from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from helpers import CHROMIUM, CHROMIUM_FLAGS, require_browser

ROOT = Path(__file__).resolve().parents[1]
SHOTS = ROOT / "screenshots"


def _first_player_cell(notebook: Path):
    """Index among all cells of the first code cell that makes a sequence player, or None."""
    cells = json.loads(notebook.read_text())["cells"]
    return next((i for i, c in enumerate(cells)
                 if c["cell_type"] == "code" and "sequence_player" in "".join(c["source"])), None)


def _widget_notebooks():
    return [nb for nb in sorted((ROOT / "notebooks").glob("*.ipynb")) if _first_player_cell(nb) is not None]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def _jupyterlab(root: Path, disabled_plugins=()):
    """A JupyterLab server on localhost over a COPY of the notebooks (autosave never touches ours)."""
    work = root / "notebooks"
    shutil.copytree(ROOT / "notebooks", work)
    config = root / "config"
    (config / "labconfig").mkdir(parents=True)
    # The news toast appears even with news_url=None and would cover cells; disable the plugin.
    plugins = ["@jupyterlab/apputils-extension:announcements", *disabled_plugins]
    (config / "labconfig" / "page_config.json").write_text(json.dumps({"disabledExtensions": {p: True for p in plugins}}))
    # JupyterLab 4 virtualises long notebooks (cells off screen are not laid out), which
    # hides a player further down from the test: render every cell.
    settings = root / "settings" / "@jupyterlab" / "notebook-extension"
    settings.mkdir(parents=True)
    (settings / "tracker.jupyterlab-settings").write_text(json.dumps({"windowingMode": "none"}))
    port, token = _free_port(), "lart-mini-test"
    env = {**os.environ, "JUPYTER_CONFIG_DIR": str(config), "JUPYTERLAB_SETTINGS_DIR": str(root / "settings")}
    log = open(root / "lab.log", "w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "jupyterlab", "--no-browser", "--allow-root", f"--port={port}",
         "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}", "--ServerApp.ip=127.0.0.1",
         f"--ServerApp.root_dir={work}", f"--LabApp.workspaces_dir={root / 'workspaces'}",
         "--LabApp.expose_app_in_browser=True"],
        cwd=work, env=env, stdout=subprocess.DEVNULL, stderr=log)
    base = f"http://127.0.0.1:{port}"
    try:
        for _ in range(120):
            try:
                urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2)
                break
            except OSError:
                time.sleep(0.5)
        else:
            raise RuntimeError("JupyterLab did not start: " + (root / "lab.log").read_text()[-2000:])
        yield base, token
    finally:
        try:  # stops the server and its kernels
            req = urllib.request.Request(f"{base}/api/shutdown?token={token}", method="POST")
            urllib.request.urlopen(req, timeout=5)
            proc.wait(timeout=20)
        except Exception:
            proc.kill()
        log.close()


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    require_browser()
    with _jupyterlab(tmp_path_factory.mktemp("lab")) as server:
        yield server


@pytest.fixture(scope="module")
def browser():
    require_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS, headless=True)
        yield b
        b.close()


def _wait(page, js: str, timeout_s: float, what: str, arg=None):
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        if page.evaluate(js, arg):
            return
        time.sleep(0.5)
    raise AssertionError(f"timed out after {timeout_s:.0f} s waiting for {what}")


KERNEL_IDLE = """() => { const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;
  const k = w && w.sessionContext && w.sessionContext.session && w.sessionContext.session.kernel;
  return !!k && k.connectionStatus === 'connected' && k.status === 'idle'; }"""
# Every non-empty code cell up to index `last` has run (its saved count was cleared first, so
# a count means this kernel ran it) and the kernel is idle.
RAN_THROUGH = """(last) => { const w = window.jupyterapp.shell.currentWidget;
  const cells = w.content.widgets.slice(0, last + 1)
    .filter(c => c.model.type === 'code' && c.model.sharedModel.source.trim());
  const k = w.sessionContext.session.kernel;
  return k.status === 'idle' && cells.every(c => c.model.executionCount !== null); }"""
# Clear the saved outputs and counts, then run the cells up to `last`: with the cell after it
# active, run-all-above runs exactly those (run-all where `last` is the final cell).
RUN_THROUGH = """async (last) => { const app = window.jupyterapp, nb = app.shell.currentWidget.content;
  await app.commands.execute('notebook:clear-all-cell-outputs');
  if (last + 1 < nb.widgets.length) { nb.activeCellIndex = last + 1;
    await app.commands.execute('notebook:run-all-above'); }
  else { await app.commands.execute('notebook:run-all-cells'); } }"""
# The first box that holds both a 3-D canvas and a slider: a sequence player. Look only in
# the notebook being tested: JupyterLab restores earlier tabs, hidden but still in the DOM.
PLAYER = """() => { const nb = window.jupyterapp.shell.currentWidget.node;
  for (const box of nb.querySelectorAll('.widget-vbox')) {
    if (box.querySelector('canvas') && box.querySelector('.widget-slider .noUi-handle')) {
      box.setAttribute('data-test', 'player'); return true; }
  } return false; }"""


ERRORS = """() => window.jupyterapp.shell.currentWidget.node
  .querySelectorAll('.jupyter-widgets-error-widget').length"""


def _canvas_png(page) -> np.ndarray:
    from PIL import Image

    png = page.locator("[data-test=player] canvas").first.screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int16)


def _open_and_run(browser, base, token, notebook):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    console = []
    page.on("console", lambda m: console.append(f"{m.type}: {m.text}"))
    # A workspace of its own, reset: JupyterLab would otherwise reopen the previous test's tab.
    page.goto(f"{base}/lab/workspaces/test-{notebook.stem}-{time.time_ns()}/tree/{notebook.name}?token={token}&reset")
    renderer = page.evaluate("""() => { const gl = document.createElement('canvas').getContext('webgl2');
        const ext = gl && gl.getExtension('WEBGL_debug_renderer_info');
        return ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : String(gl); }""")
    assert "SwiftShader" in renderer, f"WebGL is not on SwiftShader here: {renderer}"
    _wait(page, KERNEL_IDLE, 120, "a connected, idle kernel")
    last = _first_player_cell(notebook)
    page.evaluate(RUN_THROUGH, last)
    _wait(page, RAN_THROUGH, 240, f"the cells up to the first player's (cell {last}) to run", last)
    return page, console


@pytest.mark.parametrize("notebook", _widget_notebooks(), ids=lambda p: p.stem)
def test_widget_notebook_renders_and_responds(lab, browser, notebook):
    base, token = lab
    SHOTS.mkdir(exist_ok=True)
    page, console = _open_and_run(browser, base, token, notebook)
    _wait(page, PLAYER, 120, "the sequence player with its canvas")  # big meshes take a while to arrive
    page.locator("[data-test=player]").scroll_into_view_if_needed()
    time.sleep(2.0)  # let the renderer draw its first frame
    errors = page.evaluate(ERRORS)
    assert errors == 0, f"{errors} widgets failed to load; console: {console[-10:]}"
    bad = [m for m in console if "Failed to load model class" in m or "Error setting state" in m]
    assert not bad, bad
    before = _canvas_png(page)
    page.screenshot(path=str(SHOTS / f"{notebook.stem}-before.png"))
    background = np.array([0xF4, 0xF4, 0xF4])
    drawn = (np.abs(before - background).sum(axis=2) > 30).mean()
    assert drawn > 0.02, f"the 3-D canvas is (nearly) empty: {drawn:.3%} of pixels drawn"
    handle = page.locator("[data-test=player] .widget-slider .noUi-handle").first
    handle.focus()
    for _ in range(6):  # step the frame slider forward
        handle.press("ArrowRight")
    time.sleep(2.0)
    after = _canvas_png(page)
    page.screenshot(path=str(SHOTS / f"{notebook.stem}-after.png"))
    changed = (np.abs(after - before).sum(axis=2) > 30).mean()
    assert changed > 0.002, f"moving the slider did not change the rendered frame ({changed:.3%} of pixels)"
    page.close()


def test_a_missing_threejs_front_end_is_detected(browser, tmp_path):
    # The check above must be able to fail: with pythreejs' front end disabled, the same
    # notebook shows widget errors instead of a canvas.
    notebooks = _widget_notebooks()
    if not notebooks:
        pytest.skip("no widget notebook yet")
    with _jupyterlab(tmp_path, disabled_plugins=["jupyter.extensions.jupyter-threejs"]) as (base, token):
        page, _ = _open_and_run(browser, base, token, notebooks[0])
        _wait(page, f"() => ({ERRORS}) () > 0", 30, "the error widget of the disabled front end")
        page.close()
