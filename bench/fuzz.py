"""The long fuzz run of the five parsers (issue 20, item 6): tests/fuzz_targets.py.

    python -m bench.fuzz [--examples 10000] [--target NAME ...] [--seed N] [--first-only]
                         [--shrink-seconds 60]

Targets: scenario (the scenario loader), campaign (the campaign spec), cdr (the CDR decoder),
mcap (the MCAP reader and RunData.from_log), cli (the command-line parsers and the cheap
commands). Property: any input parses or raises the project's own error, nothing else, within
the time and memory bounds of tests/fuzz_targets.py.

Per target it prints the examples run (shrinking included), the wall time and the distinct
failures found, each with its exception, the last frame of its traceback and the shrunk input.
A failure found once is looked past afterwards (the same exception raised at the same place), so
one defect does not hide the others; --first-only stops a target at its first. Exit 1 if any
target failed. tests/test_fuzz.py runs the same targets, 2,000 examples each, derandomized.
"""

from __future__ import annotations

import argparse
import random
import sys
import time
import traceback
from dataclasses import dataclass, field
from datetime import timedelta
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(REPO), str(REPO / "tests")]  # the source tree, and tests/fuzz_targets.py

from tether_base.threads import limit_math_threads  # noqa: E402

limit_math_threads()  # as the CLI runs: one BLAS thread (before numpy loads)

import fuzz_targets  # noqa: E402
import hypothesis.internal.conjecture.engine  # noqa: E402
from hypothesis import HealthCheck, Phase, given, seed, settings  # noqa: E402

MAX_ROUNDS = 50  # rounds of a target (one per new failure) before it stops looking


@dataclass
class Failure:
    kind: str  # the exception's type
    where: str  # the last frame of its traceback (and the project's last frame, if another)
    message: str
    example: str  # the shrunk input, as Hypothesis printed it


@dataclass
class Result:
    target: str
    examples: int = 0
    wall_s: float = 0.0
    failures: list[Failure] = field(default_factory=list)


def _frames(exc: BaseException) -> list[traceback.FrameSummary]:
    cause = exc.__cause__ if isinstance(exc, fuzz_targets.BoundExceeded) else None
    return traceback.extract_tb((cause or exc).__traceback__)


def _where(exc: BaseException) -> tuple[str, str]:
    """(last frame, last frame in the project's own code) as 'path:line in function'."""
    def show(f):
        path = Path(f.filename)
        shown = path.relative_to(REPO) if path.is_relative_to(REPO) else path.name
        return f"{shown}:{f.lineno} in {f.name}"

    frames = _frames(exc)
    own = [f for f in frames if f.filename.startswith(str(REPO)) and "/.venv/" not in f.filename
           and "/tests/" not in f.filename and not f.filename.endswith("bench/fuzz.py")]
    last = show(frames[-1]) if frames else "?"
    return last, show(own[-1]) if own else last


def signature(exc: BaseException) -> tuple:
    """What makes two failures the same: the exception's type and where it was raised (and,
    for the targets' own assertions, what was asserted: the option, the exit code)."""
    what = str(exc).split(" = ")[0][:80] if isinstance(exc, AssertionError) else ""
    return type(exc).__name__, _where(exc)[1], what


def _leaves(exc: BaseException) -> list[BaseException]:
    if isinstance(exc, BaseExceptionGroup):
        return [leaf for e in exc.exceptions for leaf in _leaves(e)]
    return [exc]


def _failure(exc: BaseException) -> Failure:
    notes = getattr(exc, "__notes__", [])
    example = next((n for n in notes if n.startswith(("Failing", "Falsifying"))),
                   "(no example printed)")
    last, own = _where(exc)
    return Failure(type(exc).__name__, last if last == own else f"{last} (project: {own})",
                   " ".join(str(exc).split())[:300], example)


def run_target(name: str, examples: int, first_seed: int, first_only: bool,
               shrink: bool = True) -> Result:
    make_strategy, target = fuzz_targets.TARGETS[name]
    strategy = make_strategy()
    result = Result(name)
    known: set[tuple] = set()
    start = time.perf_counter()
    for round_ in range(MAX_ROUNDS):
        left = examples - result.examples
        if left <= 0:
            break

        def body(inp):
            result.examples += 1
            try:
                target(inp)
            except Exception as exc:
                if signature(exc) not in known:
                    raise  # a new failure: Hypothesis shrinks it

        phases = [Phase.generate, Phase.target] + ([Phase.shrink] if shrink else [])
        test = settings(max_examples=left, database=None, deadline=timedelta(
            milliseconds=fuzz_targets.DEADLINE_MS), suppress_health_check=[HealthCheck.too_slow],
            report_multiple_bugs=True, phases=phases)(given(strategy)(body))
        before = result.examples
        try:
            seed(first_seed + round_)(test)()
            break  # this round ran its examples without a new failure
        except Exception as exc:
            for leaf in _leaves(exc):
                if signature(leaf) not in known:
                    known.add(signature(leaf))
                    result.failures.append(_failure(leaf))
        if first_only or result.examples == before:
            break
    result.wall_s = time.perf_counter() - start
    return result


def measure(examples: int, first_seed: int = 0) -> dict:
    """For bench/run_all.py: each target's examples, wall time and failures, stopping at a
    target's first failure, unshrunk (a short pass; this module's main is the long run)."""
    fuzz_targets.workspace()
    fuzz_targets.warm_up()
    out: dict = {}
    for name in fuzz_targets.TARGETS:
        r = run_target(name, examples, first_seed, first_only=True, shrink=False)
        out.update({f"fuzz_{name}_examples": r.examples, f"fuzz_{name}_wall_s": r.wall_s,
                    f"fuzz_{name}_failures": len(r.failures)})
    return out


def report(result: Result) -> None:
    print(f"{result.target:10s} {result.examples:7d} examples {result.wall_s:8.1f} s   "
          f"{len(result.failures)} failure(s)", flush=True)
    for f in result.failures:
        print(f"    {f.kind} at {f.where}\n      {f.message}")
        print("      " + f.example.replace("\n", "\n      "), flush=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--examples", type=int, default=10_000, help="per target")
    parser.add_argument("--target", action="append", choices=sorted(fuzz_targets.TARGETS),
                        help="only this target (repeatable; default: all five)")
    parser.add_argument("--seed", type=int, default=None,
                        help="Hypothesis seed (default: a random one, printed)")
    parser.add_argument("--first-only", action="store_true",
                        help="stop each target at its first failure")
    parser.add_argument("--shrink-seconds", type=int, default=60,
                        help="time spent shrinking one failure (Hypothesis's own: 300)")
    args = parser.parse_args(argv)
    if args.examples < 1 or args.shrink_seconds < 0:
        parser.error("--examples must be >= 1 and --shrink-seconds >= 0")
    # an input that fails slowly (a hang, memory growing to the limit) is shrunk this long
    # at most, not five minutes per failure (the constant the Hypothesis docs name)
    hypothesis.internal.conjecture.engine.MAX_SHRINKING_SECONDS = args.shrink_seconds
    first_seed = random.randrange(2**32) if args.seed is None else args.seed
    print(f"seed {first_seed}, {args.examples} examples per target", flush=True)
    start = time.perf_counter()
    fuzz_targets.workspace()
    fuzz_targets.warm_up()
    print(f"workspace and warm-up: {time.perf_counter() - start:.1f} s", flush=True)
    results = []
    for name in args.target or list(fuzz_targets.TARGETS):
        results.append(run_target(name, args.examples, first_seed, args.first_only))
        report(results[-1])
    total = sum(r.wall_s for r in results)
    failed = [r.target for r in results if r.failures]
    print(f"total {total:.1f} s; " + (f"failures in {', '.join(failed)}" if failed
                                      else "no failures"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
