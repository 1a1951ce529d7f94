"""Run a campaign: expand, skip what is done, run the rest on an executor, keep every row.

The driver holds the case list and the rows (the table), never a run's time histories; rows
are written to part files in batches as chunks complete (tether_sim.campaign.results).
"""

from __future__ import annotations

import time
from pathlib import Path

from tether_sim.campaign.cases import expand_cases
from tether_sim.campaign.executors import WorkerLost, chunked, default_chunk_size, make_executor
from tether_sim.campaign.optimize import run_optimize
from tether_sim.campaign.progress import Progress
from tether_sim.campaign.results import CampaignOutcome, ResultsStore, column_order
from tether_sim.campaign.spec import CampaignSpec

__all__ = ["run_campaign", "CampaignOutcome", "CampaignIncomplete", "column_order"]


class CampaignIncomplete(RuntimeError):
    """Some cases did not run (a worker died): the table holds the rest; --resume finishes."""


def run_campaign(spec: CampaignSpec, *, executor: str | None = None, workers: int | None = None,
                 address: str | None = None, resume: bool = False, out: str | Path | None = None,
                 progress: bool = True, stream=None, analyse: bool = True) -> CampaignOutcome:
    """Run every case not yet in the table; raises CampaignIncomplete if a worker died."""
    output = Path(out) if out is not None else spec.output
    if spec.kind == "optimize":
        return run_optimize(spec, output, resume=resume, progress=progress, stream=stream,
                            analyse=analyse)
    kind = executor or spec.executor.kind
    if address is None:
        address = spec.executor.address if kind == "dask" else None
    workers = workers or spec.executor.workers
    started = time.monotonic()
    cases = expand_cases(spec)
    store = ResultsStore(output)
    done = store.prepare(spec.source_text, resume)
    todo = [c for c in cases if c.case_id not in done]
    logs_dir = str(output / "logs") if spec.keep_logs else None
    bar = Progress(len(cases), len(cases) - len(todo), stream=stream, enabled=progress)
    n_run = n_failed = 0
    lost = None
    ex = make_executor(kind, workers, address) if todo else None
    try:
        if ex is not None:
            size = spec.executor.chunk_size or default_chunk_size(len(todo), ex.workers)
            try:
                for rows in ex.run(spec, chunked(todo, size), logs_dir):
                    store.add(rows)
                    bar.update(rows)
                    n_run += len(rows)
                    n_failed += sum(r["status"] != "ok" for r in rows)
            except WorkerLost as exc:
                lost = exc
    finally:
        store.flush()  # every completed row reaches the disk, whatever happened
        if ex is not None:
            ex.close()
        bar.finish()
    table = store.consolidate(column_order(spec))
    outcome = CampaignOutcome(output, len(cases), n_run, len(cases) - len(todo), n_failed,
                              time.monotonic() - started, kind, ex.workers if ex else 0, table)
    if lost is not None:
        missing = len(cases) - len(table)
        raise CampaignIncomplete(f"{lost}; {len(table)} of {len(cases)} cases are in "
                                 f"{output}, {missing} are not: rerun with --resume to finish")
    if analyse and spec.analysis:
        from tether_sim.campaign.analyses import run_analysis

        outcome.analysis = run_analysis(spec, table, output)
    return outcome
