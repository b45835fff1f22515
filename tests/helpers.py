"""What several test files share (import as `from helpers import ...`; pytest puts tests/ on sys.path).

TINY: a LART small enough that a forward pass takes milliseconds, with every part present
(encoder, attention with a key subsample below N1, temporal Transformer, SPAdaIN decoder).

CHROMIUM, CHROMIUM_FLAGS, require_browser: the real-browser tests (test_browser.py,
test_docs.py) drive Debian's Chromium through Playwright; they skip where either is
missing, unless LART_REQUIRE_BROWSER=1 (CI sets it), which turns the skip into a failure.

tiny_wrapped_model, tiny_float64_inputs: a float64 TINY model whose decoder reads the target's
coordinates, and inputs for it (test_mirror.py, test_self_correct.py: wrappers of a model).

assert_within_limits_and_smooth: a body's motion family keeps its DOFs in range and smooth
(test_motions.py, test_hand.py, test_quadruped.py).
"""
import os
from pathlib import Path

import numpy as np
import pytest

TINY = dict(channels=8, encoder_widths=[6, 7], key_dim=5, temporal_heads=2, max_keys=64, metric_vertices=16)



def tiny_wrapped_model():
    """A float64 TINY LART in eval mode, its attention open and its decoder perturbed (seed 0)."""
    import torch

    from lart_mini import LART, LARTConfig

    torch.manual_seed(0)
    model = LART(LARTConfig(**TINY))
    with torch.no_grad():
        model.attention.gamma.fill_(0.5)
        for p in model.decoder.parameters():  # SPAdaIN starts as identity: make the target's coordinates matter
            p.add_(0.05 * torch.randn_like(p))
    return model.double().eval()


def tiny_float64_inputs(seed=1, frames=3):
    """(driving (2, frames, 70, 3), target (2, 50, 3)), float64, about 1.3 m across: inside the
    model's size range, so nothing is rescaled."""
    import torch

    g = torch.Generator().manual_seed(seed)
    return (0.2 * torch.randn(2, frames, 70, 3, generator=g, dtype=torch.float64),
            0.2 * torch.randn(2, 50, 3, generator=g, dtype=torch.float64))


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


def assert_within_limits_and_smooth(motion, times, dof_table, max_step, max_second):
    """Check one motion at times (T,) seconds; return its root translation (T, 3), metres (checked finite).

    It must move some DOF, and each moved DOF stays in its `dof_table` range ("joint.dof" ->
    (axis, (low, high) radians)) and changes by under `max_step` radians a frame, with a
    second difference under `max_second` radians (smooth, not just bounded).
    """
    dofs = motion.dofs(times)
    assert dofs, "a family must move something"
    for name, values in dofs.items():
        values = np.broadcast_to(values, times.shape)
        low, high = dof_table[name][1]
        assert values.min() >= low - 1e-9 and values.max() <= high + 1e-9, (name, values.min(), values.max())
        assert np.abs(np.diff(values)).max() < max_step, name
        assert np.abs(np.diff(values, 2)).max() < max_second, name
    root = motion.root_translation(times)
    assert root.shape == (len(times), 3) and np.isfinite(root).all()
    return root
