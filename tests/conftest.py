"""Suite-wide settings: tiny models run on one thread.

The unit tests' tensors are small, where a second intra-op thread costs more in
synchronisation than it gains, and a fixed thread count keeps reductions in one order on
every machine. Tests that time or compare thread settings (the bench) set their own.
"""
import pytest
import torch


@pytest.fixture(autouse=True, scope="session")
def _one_thread():
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
