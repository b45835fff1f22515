"""The notebooks' proof step: assert that a hand-written result equals the library's, and say so.

Every notebook that builds a piece by hand ends the piece with `cmp(...)`: it raises (so the
notebook, and nbval with it, stops) if the two differ, and prints one aligned line if they
agree. micrograd's `cmp` is the model.
"""
from __future__ import annotations

import torch


def cmp(name: str, mine: torch.Tensor, lib: torch.Tensor, atol: float | None = None,
        rtol: float | None = None, width: int = 58) -> None:
    """Raise AssertionError unless `mine` and `lib` are close; print "name  shape  matches" if they are.

    Args:
        name: what is compared, e.g. "hand-written instance norm == F.instance_norm".
        mine, lib: tensors of one shape (the hand-written and the library result).
        atol, rtol: tolerances of `torch.testing.assert_close`; None takes its defaults for
            the dtype (float32: atol 1e-5, rtol 1.3e-6). Give both or neither.
        width: column of the name in the printout.
    """
    if (atol is None) != (rtol is None):
        raise ValueError("give both atol and rtol, or neither (torch's defaults for the dtype)")
    torch.testing.assert_close(mine, lib, atol=atol, rtol=rtol)
    tolerance = "" if atol is None else f" (atol {atol:g}, rtol {rtol:g})"
    print(f"{name:<{width}} {str(tuple(mine.shape)):<18} matches{tolerance}")
