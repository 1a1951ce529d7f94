"""ruff over the project's Python, with the rule set of pyproject.toml ([tool.ruff]).

Any finding fails the test with ruff's own report (file:line:column: code message).
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
# Everything of ours that is Python: the packages, the tests, the benchmarks, the examples and
# the launch files (generated code is excluded in pyproject.toml).
PATHS = ["tether_base", "tether_sim", "tether_control", "tether_msgs_py",
         "tests", "bench", "examples", "launch"]


def test_ruff_finds_nothing():
    if importlib.util.find_spec("ruff") is None:
        pytest.skip("ruff is not installed in this interpreter (requirements.txt pins it)")
    proc = subprocess.run(
        [sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format", "concise",
         *[p for p in PATHS if (REPO / p).exists()]],
        cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"ruff check found problems:\n{proc.stdout}{proc.stderr}"
