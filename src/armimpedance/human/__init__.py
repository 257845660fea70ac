"""Published human arm impedance and the model compared with it (issue 11).

``data`` holds the entries (frozen dataclasses of ``entry``; ``lab_data`` reads a lab's own
from a CSV file, issue 20), ``joint_space`` converts the
model's endpoint matrices to joint space with the planar Jacobian of each held posture,
``metrics`` and ``compare`` compare, ``summary`` sums a comparison up into the targets,
``html`` and ``figure`` present the comparison.
"""

from __future__ import annotations

from armimpedance.human.compare import (
    comparable,
    compare,
    comparison_of,
    coverage,
    with_comparison,
)
from armimpedance.human.data import ENTRIES, entries, entry
from armimpedance.human.entry import GRADES, NOT_IN_VERDICTS, HumanEntry, Posture, Source, Value
from armimpedance.human.joint_space import planar_arm, to_endpoint, to_joint
from armimpedance.human.lab_data import read_lab_entries
from armimpedance.human.summary import Summary, basis_text, summarise

__all__ = [
    "ENTRIES",
    "GRADES",
    "NOT_IN_VERDICTS",
    "HumanEntry",
    "Posture",
    "Source",
    "Summary",
    "Value",
    "basis_text",
    "comparable",
    "compare",
    "comparison_of",
    "coverage",
    "entries",
    "entry",
    "planar_arm",
    "read_lab_entries",
    "summarise",
    "to_endpoint",
    "to_joint",
    "with_comparison",
]
