"""The notebooks' comparison helper: it passes what is equal, stops on what is not."""
import pytest
import torch

from lart_mini.checks import cmp


def test_cmp_prints_one_line_when_close(capsys):
    x = torch.randn(2, 3)
    cmp("x == x + tiny", x, x + 1e-7)
    line = capsys.readouterr().out
    assert line.startswith("x == x + tiny") and "(2, 3)" in line and "matches" in line and line.count("\n") == 1


def test_cmp_raises_on_a_difference_beyond_the_tolerance(capsys):
    x = torch.zeros(4)
    with pytest.raises(AssertionError):
        cmp("zeros == 1e-3", x, x + 1e-3)
    cmp("zeros == 1e-3 at atol 1e-2", x, x + 1e-3, atol=1e-2, rtol=0)
    assert "atol 0.01" in capsys.readouterr().out
    with pytest.raises(AssertionError):  # a shape mismatch is a difference too
        cmp("shapes", torch.zeros(3), torch.zeros(4))
    with pytest.raises(ValueError, match="both"):
        cmp("half a tolerance", x, x, atol=1e-3)
