"""Run a campaign: expand, skip what is done, run the rest on an executor, keep every row.

The driver holds the case list and the rows (the table), never a run's time histories; rows
are written to part files in batches as chunks complete (tether_sim.campaign.results).
"""

from __future__ import annotations

import signal
import time
from pathlib import Path

from tether_sim.campaign.cases import expand_cases
from tether_sim.campaign.executors import WorkerLost, chunked, default_chunk_size, make_executor
from tether_sim.campaign.optimize import run_optimize
from tether_sim.campaign.progress import Progress
from tether_sim.campaign.results import (CampaignOutcome, ResultsStore, RowsNotWritten,
                                         column_order)
from tether_sim.campaign.spec import CampaignSpec

__all__ = ["run_campaign", "CampaignOutcome", "CampaignIncomplete", "CampaignStopped",
           "column_order"]


class CampaignIncomplete(RuntimeError):
    """Some cases did not run (a worker died, the disk is full): the table holds the rest;
    --resume finishes."""


class CampaignStopped(BaseException):
    """A signal ended the campaign (raised by the command's handlers; KeyboardInterrupt for
    SIGINT). The completed rows are on disk and the workers are ended; --resume finishes."""

    def __init__(self, signum: int, message: str = ""):
        super().__init__(message or f"stopped by {signal.Signals(signum).name}")
        self.signum = signum


def run_campaign(spec: CampaignSpec, *, executor: str | None = None, workers: int | None = None,
                 address: str | None = None, resume: bool = False, overwrite: bool = False,
                 out: str | Path | None = None, progress: bool = True, stream=None,
                 analyse: bool = True) -> CampaignOutcome:
    """Run every case not yet in the table. Raises CampaignIncomplete if a worker died or the
    disk filled up, CampaignStopped on a signal (after keeping every completed row)."""
    output = Path(out) if out is not None else spec.output
    if spec.kind == "optimize":
        return run_optimize(spec, output, resume=resume, overwrite=overwrite, progress=progress,
                            stream=stream, analyse=analyse)
    kind = executor or spec.executor.kind
    if address is None:
        address = spec.executor.address if kind == "dask" else None
    workers = workers or spec.executor.workers
    started = time.monotonic()
    cases = expand_cases(spec)
    store = ResultsStore(output)
    done = store.check(spec, resume, overwrite)  # nothing written before the executor is up
    todo = [c for c in cases if c.case_id not in done]
    ex = make_executor(kind, workers, address) if todo else None
    try:
        store.prepare(spec, resume, overwrite)
    except BaseException:
        if ex is not None:
            ex.close(abort=True)
        raise
    bar = Progress(len(cases), len(cases) - len(todo), stream=stream, enabled=progress)
    stopped, counts = _run_todo(spec, ex, todo, store, bar, output)
    lost = stopped if isinstance(stopped, (WorkerLost, RowsNotWritten)) else None
    try:
        table = store.consolidate(column_order(spec), spec.fingerprint)
    except OSError as exc:
        raise CampaignIncomplete(f"the table could not be written ({exc.strerror or exc}): "
                                 f"the rows are in {store.parts}; --resume writes it") from None
    finally:
        store.close()
    in_table = f"{len(table)} of {len(cases)} cases are in {output}"
    if isinstance(stopped, (KeyboardInterrupt, CampaignStopped)):
        signum = getattr(stopped, "signum", signal.SIGINT)
        raise CampaignStopped(signum, f"stopped by {signal.Signals(signum).name}: {in_table}; "
                              "rerun with --resume to finish")
    if lost is not None or (store.disk_full and len(table) < len(cases)):
        why = str(lost) if lost is not None else f"the disk is full ({store.disk_full})"
        raise CampaignIncomplete(f"{why}; {in_table}, {len(cases) - len(table)} are not: "
                                 "rerun with --resume to finish")
    outcome = CampaignOutcome(output, len(cases), counts[0], len(cases) - len(todo), counts[1],
                              time.monotonic() - started, kind, ex.workers if ex else 0, table)
    if len(table) and "log_error" in table.columns:
        outcome.logs_not_written = int((table["log_error"].fillna("") != "").sum())
    if analyse and spec.analysis:
        from tether_sim.campaign.analyses import run_analysis

        outcome.analysis = run_analysis(spec, table, output)
    return outcome


def _run_todo(spec, ex, todo, store, bar, output) -> tuple[BaseException | None, list[int]]:
    """Run the cases on the executor, rows to the store as chunks finish. Returns what
    stopped it early (a lost worker, rows not written, a signal) and [run, not ok]."""
    counts = [0, 0]
    stopped: BaseException | None = None
    logs_dir = str(output / "logs") if spec.keep_logs else None
    try:
        if ex is not None:
            size = spec.executor.chunk_size or default_chunk_size(len(todo), ex.workers)
            for rows in ex.run(spec, chunked(todo, size), logs_dir):
                store.add(rows)
                bar.update(rows)
                counts[0] += len(rows)
                counts[1] += sum(r["status"] != "ok" for r in rows)
                if store.disk_full:  # every row so far is on disk; the next ones would not be
                    break
    except (WorkerLost, RowsNotWritten, KeyboardInterrupt, CampaignStopped) as exc:
        stopped = exc
    finally:
        try:
            store.flush()  # every completed row reaches the disk, whatever happened
        except RowsNotWritten as exc:
            stopped = stopped or exc
        finally:
            if ex is not None:
                ex.close(abort=stopped is not None or bool(store.disk_full))
            bar.finish()
    return stopped, counts
