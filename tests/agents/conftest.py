"""Agents tests run torch on one thread (tests that need more set it themselves): on a shared
2-core machine, OpenMP threads competing with other processes make small ops ~10x slower."""

from collections.abc import Iterator

import pytest
import torch


@pytest.fixture(autouse=True)
def _one_torch_thread() -> Iterator[None]:
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)
