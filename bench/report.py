"""How a benchmark run by itself prints its results: one aligned line per number, then the
whole dict as JSON (what bench/run_all.py collects into results.json)."""

from __future__ import annotations

import json

__all__ = ["print_results"]


def print_results(out: dict) -> None:
    for key, value in out.items():
        shown = f"{value:,.4g}" if isinstance(value, (int, float)) else str(value)
        print(f"{key:56s} {shown}")
    print(json.dumps(out))
