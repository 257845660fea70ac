"""What the tests of the benchmark studies share: loading a study, reading a printed digit."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

BENCHMARKS = Path(__file__).parents[2] / "benchmarks"


def load_study(filename: str) -> ModuleType:
    """``benchmarks/filename`` imported as a module (benchmarks are scripts, not a package)."""
    spec = importlib.util.spec_from_file_location(Path(filename).stem, BENCHMARKS / filename)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def rounds_to(value: float, text: str) -> bool:
    """``value`` rounds to ``text`` as printed (half a unit of its last digit)."""
    digits = len(text.split(".")[1]) if "." in text else 0
    return abs(value - float(text)) <= 0.5 * 10.0**-digits + 1e-12
