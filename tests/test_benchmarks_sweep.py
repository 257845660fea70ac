"""The sweep benchmarks' quick modes (tests/test_benchmarks.py runs the others): a file of their
own, so that CI's two workers (``--dist loadfile``) share the benchmarks."""

from __future__ import annotations

import pytest
from tests.test_benchmarks import QUICK, SWEEP, check_runs

pytestmark = pytest.mark.slow


def test_the_sweep_benchmarks_are_benchmarks() -> None:
    assert set(SWEEP) <= set(QUICK)


@pytest.mark.parametrize("name", SWEEP)
def test_sweep_benchmark_runs(name: str) -> None:
    check_runs(name)
