"""A seeded fault campaign: faults drawn at random, each run and checked against the docs.

    .venv/bin/python -m bench.faults --faults 1000 --seed 1 --table docs/reliability_table.md
    .venv/bin/python -m bench.faults --faults 1000 --seed 1 --only 17       # fault 17 alone
    .venv/bin/python -m bench.faults --faults 14 --seed 170 --mix ci \
        --log tests/faults/baseline_retrieval.mcap                          # the CI draw
    .venv/bin/python -m bench.faults --faults 1000 --seed 1 --only 1,...,500 --json a.json &
    .venv/bin/python -m bench.faults --faults 1000 --seed 1 --only 501,...,1000 --json b.json
    .venv/bin/python -m bench.faults --merge a.json b.json --table T.md   # one draw in 2 shards

Kinds (one module each, bench/faults_<kind>.py; docs/reliability.md says what each does and
what outcome is documented):
    signals    SIGINT / SIGTERM / SIGKILL to the runner or one node during a short ROS 2 run
    scenarios  a valid scenario mutated into a bad one: check and run must refuse it (exit 2);
               or a float in YAML 1.2 spelling (1e-12): check must accept it
    logs       a damaged MCAP of a short run: analyze and replay refuse or recover, say so
    rogue      a process of the campaign publishing commands or states during a run
    disk       a run with --out on a 16-200 kB tmpfs (only where mount works: root)
    campaigns  `tethersim sweep` resumed with a changed spec, signalled (driver or group),
               on a full 100-400 kB tmpfs, over the case limit, or given a bad campaign file
    inputs     a bad option or ROS_DOMAIN_ID value for run/replay/analyze/export/sweep, a log
               path that is a FIFO, /dev/zero or a directory, a cut log to analyze/export

Drawing: fault i (1-based) is drawn from random.Random(f"{seed}/{i}") alone: its kind by the
weights of --mix, then its parameters. So a fault is re-run alone with the same --seed and
--mix and --only i, and a longer draw begins with the same faults as a shorter one. (What a
signal hits depends on timing, and a damaged-log fault on the log it damages: --log.)

Each fault prints one line (index/total, kind, outcome, seconds, its parameters) and, when a
check failed, what failed. At the end: the table (kind, count, outcome counts, failures),
written as Markdown to --table and as JSON beside it (--json). Exit status 1 when any check
failed (a fault that runs into a known defect fails too: the table names the defect).
No process of a fault may outlive it: every process the campaign starts carries a marker in
its environment (bench/faults_procs.py); what is left after a fault is killed and reported.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from bench.faults_base import Check, FaultContext, Outcome
from bench.faults_procs import claimed_domain, reap_marked

__all__ = ["Fault", "FaultResult", "KINDS", "MIXES", "draw_fault", "run_fault", "run_campaign",
           "summarize", "markdown_table", "main"]

LEFTOVER_WAIT_S = 10.0  # a fault's processes have this long to end after the fault (nodes: 3 s)


def _kinds() -> dict:
    from bench import (faults_campaigns, faults_disk, faults_inputs, faults_logs, faults_rogue,
                       faults_scenarios, faults_signals)

    return {k.KIND.name: k.KIND for k in (faults_signals, faults_scenarios, faults_logs,
                                          faults_rogue, faults_disk, faults_campaigns,
                                          faults_inputs)}


KINDS = _kinds()
# weights of the kinds; `ci` is cheap (mostly no ROS) and leaves out the full disk, which needs
# root for its tmpfs (tests/faults/ runs it on its own), and the campaigns (8 s a fault).
# `default`, mean seconds a fault measured on 2 cores: signals 9.6, rogue 8.3, campaigns 8.4,
# disk 3.2, logs 1.6, scenarios 0.7, inputs 0.4; these weights: about 5.0 s a fault, 83 min
# for 1,000 (campaigns slow down most on a busy machine: at 12 s a fault, 90 min)
MIXES = {
    "default": {"signals": 3, "scenarios": 3, "logs": 2, "rogue": 2, "disk": 1, "campaigns": 3,
                "inputs": 2},
    "ci": {"signals": 2, "scenarios": 5, "logs": 4, "rogue": 2, "inputs": 4},
}


@dataclass(frozen=True)
class Fault:
    index: int  # 1-based
    kind: str
    params: dict

    def describe(self) -> str:
        return json.dumps(self.params, sort_keys=True)


@dataclass
class FaultResult:
    fault: Fault
    outcome: Outcome
    seconds: float
    known_defect: str = ""
    leftovers: list[str] = field(default_factory=list)

    @property
    def failed(self) -> bool:
        return bool(self.outcome.failures)

    def to_dict(self) -> dict:
        return {"index": self.fault.index, "kind": self.fault.kind, "params": self.fault.params,
                "outcome": self.outcome.label, "skipped": self.outcome.skipped,
                "seconds": round(self.seconds, 2), "failed": self.failed,
                "failures": [c.line() for c in self.outcome.failures],
                "known_defect": self.known_defect}


def parse_mix(text: str) -> dict[str, float]:
    """'ci', 'default' or 'signals=3,logs=1'."""
    if text in MIXES:
        return dict(MIXES[text])
    mix = {}
    for part in text.split(","):
        name, _, weight = part.partition("=")
        if name not in KINDS:
            raise ValueError(f"--mix: unknown kind {name!r}; kinds: {sorted(KINDS)}")
        mix[name] = float(weight or 1)
    return mix


def draw_fault(seed: int, index: int, mix: dict[str, float]) -> Fault:
    """Fault `index` of a draw: from its own generator, so it does not depend on the others."""
    rng = random.Random(f"{seed}/{index}")
    names = sorted(mix)
    kind = rng.choices(names, weights=[mix[n] for n in names])[0]
    return Fault(index, kind, KINDS[kind].draw(rng))


def run_fault(fault: Fault, ctx: FaultContext) -> FaultResult:
    """Run one fault in a folder of its own and check it; its processes are reaped after."""
    kind = KINDS[fault.kind]
    fault_dir = ctx.work / f"fault-{fault.index:04d}-{fault.kind}"
    fault_dir.mkdir(parents=True, exist_ok=True)
    marker = ctx.marker(fault.index)
    started = time.monotonic()
    why_not = kind.unavailable(ctx)
    if why_not:
        return FaultResult(fault, Outcome("skipped", skipped=why_not), 0.0)
    try:
        with claimed_domain() as domain:
            outcome = kind.run(fault.params, ctx, fault_dir, marker, domain)
    except Exception as exc:  # the campaign's own error: reported as a failed fault, not lost
        import traceback

        outcome = Outcome("campaign error", [Check("the fault ran", False,
                                                   f"{type(exc).__name__}: {exc}")])
        (fault_dir / "campaign_error.txt").write_text(traceback.format_exc())
    left = reap_marked(marker, LEFTOVER_WAIT_S)
    outcome.check("no process of the fault left alive", not left,
                  "; ".join(f"pid {p.pid} {p.command}" for p in left) + " (killed)")
    known = outcome.known_defect or getattr(kind, "known_defect", lambda p: "")(fault.params)
    return FaultResult(fault, outcome, time.monotonic() - started,
                       known if outcome.failures else "", [f"{p.pid} {p.command}" for p in left])


def progress_line(result: FaultResult, total: int) -> str:
    f = result.fault
    verdict = "FAIL" if result.failed else "skip" if result.outcome.skipped else "ok"
    width = len(str(total))
    line = (f"[{f.index:>{width}}/{total}] {f.kind:<9} {result.outcome.label:<24} {verdict:<4} "
            f"{result.seconds:6.1f} s  {f.describe()}")
    for check in result.outcome.failures:
        line += f"\n      {check.line()}"
    if result.known_defect:
        line += f"\n      known defect {result.known_defect}"
    if result.outcome.skipped:
        line += f"\n      skipped: {result.outcome.skipped}"
    return line


@dataclass
class CampaignConfig:
    faults: int
    seed: int
    mix: dict[str, float]
    only: list[int] | None = None
    work: Path | None = None
    keep: bool = False  # keep the folders of faults that passed (failed ones are always kept)
    log: Path | None = None  # the damaged-logs kind's baseline MCAP (default: made once)


def run_campaign(config: CampaignConfig, say=print) -> list[FaultResult]:
    work = Path(config.work or tempfile.mkdtemp(prefix="tethersim-faults-"))
    work.mkdir(parents=True, exist_ok=True)
    ctx = FaultContext(work, marker_prefix=f"{os.getpid()}-{config.seed}")
    if config.log is not None:
        ctx.cache["baseline log path"] = Path(config.log).resolve()
    indices = config.only or list(range(1, config.faults + 1))
    mix_text = ",".join(f"{k}={v:g}" for k, v in sorted(config.mix.items()))
    say(f"fault campaign: seed {config.seed}, {len(indices)} of {config.faults} faults, "
        f"mix {mix_text}, work {work}")
    log = f" --log {config.log}" if config.log is not None else ""
    say(f"  one fault alone: python -m bench.faults --seed {config.seed} --faults "
        f"{config.faults} --mix {mix_text}{log} --only INDEX")
    results = []
    for index in indices:
        fault = draw_fault(config.seed, index, config.mix)
        result = run_fault(fault, ctx)
        results.append(result)
        say(progress_line(result, config.faults))
        sys.stdout.flush()
        folder = work / f"fault-{index:04d}-{fault.kind}"
        if not result.failed and not config.keep:
            shutil.rmtree(folder, ignore_errors=True)
    for note in ctx.cache.get("notes", []):
        say(f"note: {note}")
    return results


# ---- the table ---------------------------------------------------------------------------

def summarize(results: list[FaultResult]) -> list[dict]:
    """One row per kind: count, outcome counts, failures, seconds, known defects."""
    rows = []
    for kind in sorted({r.fault.kind for r in results}):
        mine = [r for r in results if r.fault.kind == kind]
        rows.append({
            "kind": kind,
            "count": len(mine),
            "outcomes": dict(sorted(Counter(r.outcome.label for r in mine).items())),
            "failures": sum(r.failed for r in mine),
            "failed_faults": [r.fault.index for r in mine if r.failed],
            "known_defects": dict(sorted(Counter(r.known_defect for r in mine
                                                 if r.known_defect).items())),
            "skipped": sorted({r.outcome.skipped for r in mine if r.outcome.skipped}),
            "seconds": round(sum(r.seconds for r in mine), 1),
            "mean_seconds": round(sum(r.seconds for r in mine) / len(mine), 2),
        })
    return rows


def markdown_table(rows: list[dict], header: str) -> str:
    lines = [header, "", "| kind | count | outcomes | failures | mean s | notes |",
             "| --- | --- | --- | --- | --- | --- |"]
    for row in rows:
        outcomes = ", ".join(f"{k} × {v}" for k, v in row["outcomes"].items())
        shown = ", ".join(map(str, row["failed_faults"][:12]))
        more = ", ..." if len(row["failed_faults"]) > 12 else ""
        failed = f"{row['failures']} (faults {shown}{more})" if row["failures"] else "0"
        notes = "; ".join([f"{k} × {v}" for k, v in row["known_defects"].items()]
                          + [f"skipped: {s}" for s in row["skipped"]])
        lines.append(f"| {row['kind']} | {row['count']} | {outcomes} | {failed} | "
                     f"{row['mean_seconds']:.1f} | {notes} |")
    total = sum(r["count"] for r in rows)
    failures = sum(r["failures"] for r in rows)
    seconds = sum(r["seconds"] for r in rows)
    lines.append(f"| all | {total} | | {failures} | {seconds / max(total, 1):.1f} | "
                 f"{seconds / 60:.1f} min in all |")
    return "\n".join(lines) + "\n"


def write_table(results: list[FaultResult], config: CampaignConfig, table: Path | None,
                json_path: Path | None) -> str:
    rows = summarize(results)
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    mix_text = ",".join(f"{k}={v:g}" for k, v in sorted(config.mix.items()))
    header = (f"Fault campaign, seed {config.seed}, {len(results)} faults, mix {mix_text}, "
              f"{stamp}, `python -m bench.faults --faults {config.faults} --seed {config.seed} "
              f"--mix {mix_text}`")
    text = markdown_table(rows, header)
    if table is not None:
        table.parent.mkdir(parents=True, exist_ok=True)
        table.write_text(text)
    if json_path is not None:
        json_path.parent.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json.dumps({
            "seed": config.seed, "faults": config.faults, "mix": config.mix, "date": stamp,
            "rows": rows, "results": [r.to_dict() for r in results]}, indent=1) + "\n")
    return text


def results_from_json(paths: list[Path]) -> tuple[list[FaultResult], dict]:
    """The faults of one or more --json files (shards of one draw: --only ranges run at once)
    as results, in index order, and the first file's header (seed, faults, mix)."""
    results, header = {}, {}
    for path in paths:
        data = json.loads(Path(path).read_text())
        header = header or data
        if (data["seed"], data["faults"], data["mix"]) != (header["seed"], header["faults"],
                                                            header["mix"]):
            raise ValueError(f"{path}: another draw (seed, faults or mix differ)")
        for r in data["results"]:
            failures = [Check(line, False) for line in r["failures"]]
            outcome = Outcome(r["outcome"], failures, r["skipped"])
            results[r["index"]] = FaultResult(Fault(r["index"], r["kind"], r["params"]), outcome,
                                              r["seconds"], r["known_defect"])
    return [results[i] for i in sorted(results)], header


def merge_shards(paths: list[Path], table: Path | None, json_path: Path | None) -> int:
    """--merge: one table of a draw run in shards."""
    results, header = results_from_json(paths)
    config = CampaignConfig(header["faults"], header["seed"], header["mix"])
    print(write_table(results, config, table, json_path), end="")
    failed = [r.fault.index for r in results if r.failed]
    print(f"{len(results)} faults, {len(failed)} failed" + (f": {failed}" if failed else ""))
    return 1 if failed else 0


def make_log(path: Path) -> int:
    """Write the log of one short run over ROS 2 to `path` (a fixed baseline for --log: the
    damaged-log faults of a draw then damage the same bytes every time)."""
    from bench.faults_logs import make_baseline_log

    with tempfile.TemporaryDirectory(prefix="tethersim-faults-") as work:
        ctx = FaultContext(Path(work), marker_prefix=f"{os.getpid()}-log")
        source = make_baseline_log(ctx)
        path.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, path)
    print(f"baseline log: {path} ({path.stat().st_size:,} bytes)")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.faults",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--faults", type=int, default=100, help="faults in the draw (default 100)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--mix", default="default",
                        help=f"kind weights: {', '.join(MIXES)} or e.g. signals=3,logs=1 (kinds: "
                             f"{', '.join(KINDS)})")
    parser.add_argument("--only", default=None,
                        help="run only these fault indices (e.g. 17 or 3,17)")
    parser.add_argument("--table", type=Path, default=None, help="write the Markdown table here")
    parser.add_argument("--json", type=Path, default=None,
                        help="write the table and every fault's result as JSON (default: beside "
                             "--table, .json)")
    parser.add_argument("--work", type=Path, default=None,
                        help="folder for the faults' files (default: a new temporary folder)")
    parser.add_argument("--keep", action="store_true", help="keep the folders of passed faults")
    parser.add_argument("--log", type=Path, default=None,
                        help="baseline MCAP for the logs kind (default: one short run, made once)")
    parser.add_argument("--make-log", type=Path, default=None, metavar="PATH",
                        help="only make a baseline MCAP (one short run over ROS 2) at PATH")
    parser.add_argument("--merge", type=Path, nargs="+", default=None, metavar="JSON",
                        help="only merge the --json files of shards of one draw (--only ranges "
                             "run at the same time) into one --table / --json")
    args = parser.parse_args(argv)
    if args.make_log is not None:
        return make_log(args.make_log)
    if args.merge:
        return merge_shards(args.merge, args.table, args.json)
    try:
        mix = parse_mix(args.mix)
    except ValueError as exc:
        parser.error(str(exc))
    only = [int(i) for i in args.only.split(",")] if args.only else None
    if only and any(not 1 <= i <= args.faults for i in only):
        parser.error(f"--only: indices are 1..{args.faults}")
    config = CampaignConfig(args.faults, args.seed, mix, only, args.work, args.keep, args.log)
    results = run_campaign(config)
    json_path = args.json or (args.table.with_suffix(".json") if args.table else None)
    print()
    print(write_table(results, config, args.table, json_path), end="")
    failed = [r.fault.index for r in results if r.failed]
    print(f"{len(results)} faults, {len(failed)} failed" + (f": {failed}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
