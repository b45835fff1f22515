"""What several test files share (import as `from helpers import ...`; pytest puts tests/ on sys.path).

TINY: a LART small enough that a forward pass takes milliseconds, with every part present
(encoder, attention with a key subsample below N1, temporal Transformer, SPAdaIN decoder).

CHROMIUM, CHROMIUM_FLAGS, require_browser: the real-browser tests (test_browser.py,
test_docs.py) drive Debian's Chromium through Playwright; they skip where either is
missing, unless LART_REQUIRE_BROWSER=1 (CI sets it), which turns the skip into a failure.
"""
import os
from pathlib import Path

import pytest

TINY = dict(channels=8, encoder_widths=[6, 7], key_dim=5, temporal_heads=2, max_keys=64, metric_vertices=16)

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                  "--ignore-gpu-blocklist", "--disable-background-networking", "--disable-component-update",
                  "--disable-sync", "--no-first-run", "--disable-quic"]


def require_browser():
    missing = []
    if not Path(CHROMIUM).exists():
        missing.append(f"Chromium at {CHROMIUM} (apt-get install chromium)")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        missing.append("Playwright for Python (pip install playwright)")
    if missing:
        msg = "browser test needs " + " and ".join(missing)
        if os.environ.get("LART_REQUIRE_BROWSER") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
