"""Fault kind `campaigns`: `tethersim sweep` resumed with another spec, signalled, on a full
disk, too large, or given a bad campaign file (issue 20, items 1-3).

Documented (tether_sim/campaign/cli.py, docs/campaigns.md): exit 0 done; 1 some cases not run
("N of M cases are in OUT"); 2 a bad file or argument (nothing ran, no output folder made);
3 every row is in the table but some logs keep_logs asked for were not written (column
log_error); 128 + n stopped by signal n (rows kept, workers ended, "--resume" finishes). A
table holds one campaign: every row carries campaign_fingerprint, <out>/campaign.json holds
it, and `--resume` of another spec is refused naming the change. Pool workers die with their
driver, SIGKILL included, within a few seconds. Parts are written whole or not at all: no
temporary file (`.<name>.tmp`, `.<case>.mcap.part*`, `.reserve`) is left.

Variants (every campaign is the retrieval, `base_scenario` a copy in the fault's folder):
  resume_changed  a 4-case campaign run, then resumed with a change (an override added or
                  changed, the grid's num changed, the base scenario's content changed, a
                  metric added): exit 2 naming the change, the table untouched (one
                  fingerprint, case_index unique); then --overwrite: exit 0, the new campaign
                  alone in the table
  signal          SIGKILL, SIGTERM, SIGINT or SIGHUP to the driver of a 40-case Python-loop
                  campaign (one orbit a case, about 0.5 s), or to its process group as a
                  terminal sends it, at a drawn delay after campaign.json appears: no
                  process of it alive 5 s after the driver ended, exit 128 + n for a caught
                  signal with "stopped by SIG...: N of 40 cases are in", the parts' rows
                  unique with one fingerprint, no temporary file; then --resume: exit 0,
                  every case once, "N done before"
  full_disk       a 40-case campaign, keep_logs drawn, --out on a tmpfs of 100-400 kB (only
                  where mount works: root): exit 0, 1 or 3 as documented, no temporary file,
                  every row once, each with its log or a log_error
  too_large       samples or a grid product over the case limit, or --max-cases below the
                  campaign's count: exit 2 within 30 s naming the count and --max-cases,
                  nothing written
  bad_file        a FIFO, /dev/zero, a directory, a file over 1 MB, lognormal mean 1000, a grid
                  from -1e308 to 1e308, output naming a file, a bad --address: exit 2 within
                  30 s, one error line, no output folder (the file named as output untouched)
"""

from __future__ import annotations

import os
import random
import shutil
import signal
import time
from pathlib import Path

from bench.faults_base import FaultContext, Outcome, RETRIEVAL, exit_code_in, no_traceback
from bench.faults_procs import Finished, Spawned, cli_argv, fault_env, marked_processes
from bench.faults_procs import run_bounded
from bench.faults_runs import wait_for

__all__ = ["KIND", "Campaigns", "campaign_text", "temporaries", "CHANGES"]

VARIANTS = {"resume_changed": 3, "signal": 4, "full_disk": 2, "too_large": 1, "bad_file": 2}
# change -> what the refusal must say
CHANGES = {"override_added": "overrides.run.control_period_s added",
           "override_changed": "overrides.run.duration_orbits: 0.004 -> 0.005",
           "grid_num": "4 values -> 5 values",
           "base_content": "the base scenario's content",
           "metric_added": "max_abs_theta_deg"}
SIGNALS = ("SIGKILL", "SIGTERM", "SIGINT", "SIGHUP")
MAX_DELAY_S = 8.0  # the 40 cases take 8-20 s on two workers (busy machine: the longer)
TOO_LARGE = ("samples", "grid_product", "max_cases")
BAD_FILES = ("fifo", "dev_zero", "directory", "too_big", "lognormal", "wide_grid",
             "output_file", "address")
BAD_ADDRESSES = ("garbage", "tcp://nohost", "tcp://127.0.0.1:", "")
SWEEP_TIMEOUT_S = 240.0
REFUSE_TIMEOUT_S = 30.0
WORKERS_GONE_S = 5.0  # "no process after a few seconds"
SHORT_ORBITS = 0.004  # a case of about 0.1 s
LONG_ORBITS = 1.0  # a Python-loop case of about 0.5 s
METRICS = ("max_tension_N", "final_length_m")


def campaign_text(base: Path, out: Path | str, *, num: int = 4, orbits: float = SHORT_ORBITS,
                  loop: str = "auto", overrides: str = "", metrics=METRICS, extra: str = "",
                  parameters: str = "") -> str:
    """A campaign over the in-plane angle of the retrieval at `base`."""
    return (f"name: fault\nbase_scenario: {base}\n"
            f"overrides: {{run.duration_orbits: {orbits}{overrides}}}\n"
            "parameters:\n"
            "  - {path: initial_state.theta_deg, kind: grid, start: 0.0, stop: 9.0, "
            f"num: {num}}}\n"
            f"{parameters}metrics: [{', '.join(metrics)}]\noutput: {out}\nloop: {loop}\n{extra}")


def temporaries(folder: Path) -> list[str]:
    """Temporary files below `folder`: .<name>.tmp, .<case>.mcap.part*, the .reserve."""
    if not folder.exists():
        return []
    return sorted(str(p.relative_to(folder)) for p in folder.rglob(".*")
                  if ".tmp" in p.name or ".part" in p.name or p.name == ".reserve")


def draw(rng: random.Random) -> dict:
    variant = rng.choices(list(VARIANTS), weights=list(VARIANTS.values()))[0]
    params: dict = {"variant": variant}
    if variant == "resume_changed":
        params["change"] = rng.choice(sorted(CHANGES))
        params["workers"] = rng.choice([1, 2])
    elif variant == "signal":
        params["signal"] = rng.choice(SIGNALS)
        params["delay_s"] = round(rng.uniform(0.0, MAX_DELAY_S), 3)
        params["to"] = rng.choice(["driver", "group"])  # group: as a terminal's Ctrl-C
    elif variant == "full_disk":
        params["size_kB"] = rng.randrange(100, 401)
        params["keep_logs"] = rng.random() < 0.7
    elif variant == "too_large":
        params["how"] = rng.choice(TOO_LARGE)
        params["n"] = {"samples": rng.choice([50_001, 20_000_000, 10 ** 9, 10 ** 15]),
                       "grid_product": rng.choice([450, 1000, 1_000_000]),
                       "max_cases": rng.randrange(1, 40)}[params["how"]]
    else:
        params["file"] = rng.choice(BAD_FILES)
        if params["file"] == "address":
            params["address"] = rng.choice(BAD_ADDRESSES)
        if params["file"] == "too_big":
            params["bytes"] = rng.choice([1_000_001, 1_100_000, 50_000_000])
    return params


# ---- running sweeps and reading their tables ---------------------------------------------------

class _Sweeps:
    """The fault's sweeps: one environment (marker, domain), one folder, each bounded."""

    def __init__(self, fault_dir: Path, marker: str, domain: int):
        self.dir, self.marker = fault_dir, marker
        self.env = fault_env(marker, domain)
        self.cwd = fault_dir / "cwd"  # nothing may be written into the current folder
        self.cwd.mkdir(parents=True, exist_ok=True)
        self.n = 0

    def run(self, *args, timeout_s: float = SWEEP_TIMEOUT_S) -> Finished:
        self.n += 1
        return run_bounded(cli_argv("sweep", *args, "--quiet"), self.env, self.dir,
                           f"sweep-{self.n}", timeout_s, cwd=self.cwd)

    def start(self, *args) -> Spawned:
        self.n += 1
        return Spawned(cli_argv("sweep", *args, "--quiet"), self.env, self.dir,
                       f"sweep-{self.n}", cwd=self.cwd)

    def base(self) -> Path:
        path = self.dir / "base.yaml"
        if not path.exists():
            shutil.copyfile(RETRIEVAL, path)
        return path

    def write(self, name: str, text: str) -> Path:
        path = self.dir / name
        path.write_text(text)
        return path


def _parts(out: Path):
    from tether_sim.campaign.results import read_parts

    return read_parts(out / "parts")


def _table(out: Path):
    import pandas as pd

    path = out / "results.parquet"
    return pd.read_parquet(path) if path.exists() else None


def _fingerprint(out: Path) -> str | None:
    import json

    try:
        return json.loads((out / "campaign.json").read_text())["fingerprint"]
    except (OSError, ValueError, KeyError):
        return None


def _check_one_campaign(outcome: Outcome, rows, out: Path, who: str, n_cases: int | None = None,
                        every: bool = False) -> None:
    """One campaign in `rows`: case_index unique (and 0..n-1 when `every`), one fingerprint,
    campaign.json's."""
    if rows is None:
        outcome.check(f"{who}: the table exists", False, f"no results.parquet in {out}")
        return
    indices = sorted(rows["case_index"]) if len(rows) else []
    outcome.check(f"{who}: every case_index once", len(set(indices)) == len(indices),
                  f"{len(indices)} rows, {len(set(indices))} cases")
    prints = set(rows["campaign_fingerprint"].astype(str)) if len(rows) else set()
    manifest = _fingerprint(out)
    outcome.check(f"{who}: one fingerprint, campaign.json's", not prints or prints == {manifest},
                  f"rows {sorted(prints)}, campaign.json {manifest}")
    if every:
        outcome.check(f"{who}: each of the {n_cases} cases exactly once",
                      indices == list(range(n_cases)),
                      f"{len(indices)} rows, case_index {indices[:8]}...")


def _check_no_temporaries(outcome: Outcome, out: Path, who: str) -> None:
    left = temporaries(out)
    outcome.check(f"{who}: no temporary file", not left, ", ".join(left[:6]))


# ---- (a) resume of a changed spec ------------------------------------------------------------

def _changed(params: dict, sweeps: _Sweeps, out: Path) -> Path:
    """The campaign file with the drawn change (the base scenario changed in place)."""
    change, base = params["change"], sweeps.base()
    if change == "base_content":
        base.write_text(base.read_text().replace("subsatellite_mass_kg: 500.0",
                                                 "subsatellite_mass_kg: 510.0", 1))
        return sweeps.write("first.yaml", campaign_text(base, out))
    text = {"override_added": lambda: campaign_text(base, out, overrides=", "
                                                    "run.control_period_s: 2.0"),
            "override_changed": lambda: campaign_text(base, out, orbits=0.005),
            "grid_num": lambda: campaign_text(base, out, num=5),
            "metric_added": lambda: campaign_text(base, out,
                                                  metrics=METRICS + ("max_abs_theta_deg",))}
    return sweeps.write("changed.yaml", text[change]())


def _run_resume_changed(params: dict, sweeps: _Sweeps, outcome: Outcome) -> None:
    out = sweeps.dir / "out"
    first = sweeps.write("first.yaml", campaign_text(sweeps.base(), out))
    workers = ["--workers", str(params["workers"])]
    done = sweeps.run(first, *workers)
    no_traceback(outcome, done, "first sweep")
    if not exit_code_in(outcome, done, {0}, "first sweep"):
        outcome.label = "first sweep failed"
        return
    before = (out / "results.parquet").read_bytes()
    old_print = _fingerprint(out)
    changed = _changed(params, sweeps, out)
    again = sweeps.run(changed, "--resume", *workers)
    no_traceback(outcome, again, "--resume of the changed spec")
    exit_code_in(outcome, again, {2}, "--resume of the changed spec")
    outcome.check("--resume: 'holds another campaign'", "holds another campaign" in again.stderr,
                  again.stderr.strip()[-300:])
    needle = CHANGES[params["change"]]
    outcome.check(f"--resume: names the change ({needle!r})", needle in again.stderr,
                  again.stderr.strip()[-300:])
    outcome.check("--resume: the table untouched",
                  (out / "results.parquet").read_bytes() == before, "results.parquet changed")
    _check_one_campaign(outcome, _table(out), out, "after --resume", 4, every=True)
    over = sweeps.run(changed, "--overwrite", *workers)
    no_traceback(outcome, over, "--overwrite")
    exit_code_in(outcome, over, {0}, "--overwrite")
    n_new = 5 if params["change"] == "grid_num" else 4
    _check_one_campaign(outcome, _table(out), out, "after --overwrite", n_new, every=True)
    outcome.check("--overwrite: the new campaign's fingerprint", _fingerprint(out) != old_print,
                  f"campaign.json still {old_print}")
    _check_no_temporaries(outcome, out, "after --overwrite")
    outcome.label = ("refused, overwritten" if again.returncode == 2 and over.returncode == 0
                     else f"resume exit {again.returncode}, overwrite exit {over.returncode}")


# ---- (b) a signal to the driver ----------------------------------------------------------------

def _signal_driver(params: dict, sweeps: _Sweeps, path: Path, out: Path):
    """Start the campaign, signal its driver after the delay; (its end, signalled?)."""
    with sweeps.start(path, "--workers", "2") as driver:
        wait_for(lambda: driver.poll() is not None or (out / "campaign.json").exists(), 120.0)
        time.sleep(params["delay_s"])
        sent = driver.poll() is None
        if sent:  # the group is the driver's own session: only this fault's processes
            kill = os.killpg if params.get("to") == "group" else os.kill
            kill(driver.pid, getattr(signal, params["signal"]))
        code = driver.wait(60.0)
        finished = driver.finished(timed_out=code is None)
    return finished, sent


def _run_signal(params: dict, sweeps: _Sweeps, outcome: Outcome) -> None:
    out = sweeps.dir / "out"
    path = sweeps.write("long.yaml", campaign_text(sweeps.base(), out, num=40,
                                                   orbits=LONG_ORBITS, loop="python"))
    finished, sent = _signal_driver(params, sweeps, path, out)
    # the workers end with their driver (parent-death signal): every marked process within 5 s
    left = wait_for(lambda: not marked_processes(sweeps.marker), WORKERS_GONE_S)
    outcome.check(f"no process of the campaign alive {WORKERS_GONE_S:g} s after the driver",
                  left, "; ".join(f"{p.pid} {p.command[:60]}"
                                  for p in marked_processes(sweeps.marker)))
    no_traceback(outcome, finished, "the signalled driver")
    kept = _parts(out)
    completed = finished.returncode == 0 and len(kept) == 40
    sig = getattr(signal, params["signal"])
    expected = {0} if not sent else {-9} if sig == signal.SIGKILL else {128 + sig}
    if sent:
        expected.add(0)  # the signal may land as the driver exits: then the table is whole
    exit_code_in(outcome, finished, expected, f"sweep given {params['signal']}")
    after = "after the campaign completed (its table is whole)" in finished.stderr
    if sent and finished.returncode == 128 + sig and after:  # landed after the table was whole
        outcome.check("a signal after completion: every case in the table", len(kept) == 40,
                      f"{len(kept)} of 40 rows")
    elif sent and finished.returncode == 128 + sig:
        said = f"stopped by {params['signal']}: {len(kept)} of 40 cases are in"
        outcome.check(f"the driver says {said!r} and --resume", said in finished.stderr
                      and "--resume" in finished.stderr, finished.stderr.strip()[-300:])
    if finished.returncode == 0:
        outcome.check("exit 0: every case in the table", completed, f"{len(kept)} of 40 rows")
    _check_one_campaign(outcome, kept, out, "the parts")
    if sig != signal.SIGKILL:  # a SIGKILL may land inside a write: --resume clears it
        _check_no_temporaries(outcome, out, "after the signal")
    resumed = sweeps.run(path, "--resume", "--workers", "2")
    no_traceback(outcome, resumed, "--resume")
    exit_code_in(outcome, resumed, {0}, "--resume")
    table = _table(out)
    _check_one_campaign(outcome, table, out, "after --resume", 40, every=True)
    if table is not None:
        outcome.check("after --resume: every case ok", set(table["status"]) == {"ok"},
                      f"status {sorted(set(table['status']))}")
    outcome.check("--resume: says how many were done before",
                  f"{len(kept)} done before" in resumed.stdout, resumed.stdout.strip()[-200:])
    _check_no_temporaries(outcome, out, "after --resume")
    phase = "completed first" if completed else f"exit {finished.returncode}"
    outcome.label = f"{phase}, resumed exit {resumed.returncode}"


# ---- (c) a full disk ---------------------------------------------------------------------------

def _run_full_disk(params: dict, sweeps: _Sweeps, outcome: Outcome, ctx: FaultContext) -> None:
    from bench.faults_disk import _mount, _umount, can_mount_tmpfs

    why_not = can_mount_tmpfs(ctx)
    if why_not:
        outcome.skipped, outcome.label = why_not, "skipped"
        return
    mount = sweeps.dir / "small"
    done = _mount(mount, params["size_kB"])
    if not outcome.check("tmpfs mounted", done.returncode == 0, done.stderr.strip()[:200]):
        outcome.label = "no tmpfs"
        return
    out = mount / "out"
    extra = "keep_logs: true\n" if params["keep_logs"] else ""
    path = sweeps.write("disk.yaml", campaign_text(sweeps.base(), out, num=40, extra=extra))
    try:
        finished = sweeps.run(path, "--workers", "1")
        _check_full_disk(params, outcome, finished, out)
        if outcome.failures:  # keep what the full disk held for a look afterwards
            shutil.copytree(out, sweeps.dir / "out-copy", dirs_exist_ok=True)
    finally:
        _umount(mount)


def _check_full_disk(params: dict, outcome: Outcome, finished: Finished, out: Path) -> None:
    no_traceback(outcome, finished, "sweep on a full disk")
    exit_code_in(outcome, finished, {0, 1, 3}, "sweep on a full disk")
    _check_no_temporaries(outcome, out, "on the full disk")
    rows = _parts(out)
    _check_one_campaign(outcome, rows, out, "the parts")
    errors = rows["log_error"].fillna("").astype(str) if len(rows) else []
    if params["keep_logs"] and len(rows):
        logs = {p.name for p in (out / "logs").glob("*.mcap")} if (out / "logs").is_dir() else set()
        bad = [int(r.case_index) for r, err in zip(rows.itertuples(), errors)
               if not err and not (isinstance(r.log_file, str) and r.log_file
                                   and Path(r.log_file).name in logs)]
        outcome.check("every row has its log or a log_error", not bad, f"cases {bad[:8]}")
    missing_logs = int(sum(bool(e) for e in errors))
    code = finished.returncode
    if code == 0:
        outcome.check("exit 0: every case, every log", len(rows) == 40 and not missing_logs,
                      f"{len(rows)} rows, {missing_logs} logs missing")
    elif code == 3:
        said = f"{missing_logs} of 40 run logs could not be written"
        outcome.check("exit 3: every case, the missing logs counted", len(rows) == 40
                      and missing_logs > 0 and said in finished.stderr,
                      f"{len(rows)} rows; {finished.stderr.strip()[-200:]}")
    elif code == 1:  # cases not run, or every row in parts/ but no room for the table
        said = (f"{len(rows)} of 40 cases" if len(rows) < 40 else "the table could not be written")
        outcome.check(f"exit 1: says {said!r} and --resume", said in finished.stderr
                      and "--resume" in finished.stderr, finished.stderr.strip()[-300:])
    outcome.label = (f"exit {code}" + (", logs missing" if missing_logs else "")
                     + ("" if len(rows) == 40 else ", rows missing"))


# ---- (d) too large, (e) a bad campaign file -------------------------------------------------

_RANDOM = ("  - {path: model.params.subsatellite_mass_kg, kind: random, distribution: uniform, "
           "params: {low: 400, high: 600}}\n")


def _too_large(params: dict, sweeps: _Sweeps, out: Path) -> tuple[list, list[str]]:
    """(the sweep's arguments, what its error must say)."""
    base, n = sweeps.base(), params["n"]
    if params["how"] == "samples":
        text = campaign_text(base, out, parameters=_RANDOM, extra=f"samples: {n}\n")
        return [sweeps.write("big.yaml", text)], [f"{4 * n:,} cases", "--max-cases"]
    if params["how"] == "grid_product":
        grid = (f"  - {{path: initial_state.phi_deg, kind: grid, start: 0, stop: 1, num: {n}}}\n"
                f"  - {{path: model.params.subsatellite_mass_kg, kind: grid, start: 300, "
                f"stop: 700, num: {n}}}\n")
        text = campaign_text(base, out, parameters=grid)
        return [sweeps.write("big.yaml", text)], [f"{4 * n * n:,} cases", "--max-cases"]
    path = sweeps.write("forty.yaml", campaign_text(base, out, num=40))
    return [path, "--max-cases", str(n)], ["40 cases", "--max-cases"]


def _bad_file(params: dict, sweeps: _Sweeps, out: Path) -> tuple[list, str]:
    kind, base = params["file"], sweeps.base()
    if kind == "fifo":
        fifo = sweeps.dir / "campaign.fifo"
        if not fifo.exists():
            os.mkfifo(fifo)
        return [fifo], "not a regular file"
    if kind == "dev_zero":
        return ["/dev/zero"], "not a regular file"
    if kind == "directory":
        folder = sweeps.dir / "a_folder.yaml"
        folder.mkdir(exist_ok=True)
        return [folder], "directory"
    if kind == "too_big":
        text = campaign_text(base, out)
        text += "#" * max(0, params["bytes"] - len(text) - 1) + "\n"
        return [sweeps.write("big.yaml", text)], "1,000,000 bytes"
    if kind == "lognormal":
        param = ("  - {path: model.params.subsatellite_mass_kg, kind: random, distribution: "
                 "lognormal, params: {mean: 1000, sigma: 0.1}}\n")
        text = campaign_text(base, out, parameters=param, extra="samples: 3\n")
        return [sweeps.write("lognormal.yaml", text)], "lognormal"
    if kind == "wide_grid":
        text = campaign_text(base, out).replace("start: 0.0, stop: 9.0",
                                                "start: -1e308, stop: 1e308")
        return [sweeps.write("wide.yaml", text)], "spans more than a float"
    if kind == "output_file":
        return [sweeps.write("to_file.yaml", campaign_text(base, sweeps.dir / "a_file"))], \
            "is a file"
    path = sweeps.write("ok.yaml", campaign_text(base, out))
    return [path, f"--address={params['address']}"], "argument --address"


def _run_refused(params: dict, sweeps: _Sweeps, outcome: Outcome) -> None:
    out = sweeps.dir / "out"
    afile = sweeps.dir / "a_file"
    afile.write_text("mine\n")
    if params["variant"] == "too_large":
        args, needles = _too_large(params, sweeps, out)
    else:
        args, needle = _bad_file(params, sweeps, out)
        needles = [needle]
    started = time.monotonic()
    finished = sweeps.run(*args, timeout_s=REFUSE_TIMEOUT_S)
    no_traceback(outcome, finished, "sweep")
    exit_code_in(outcome, finished, {2}, "sweep of a bad campaign")
    outcome.check(f"refused within {REFUSE_TIMEOUT_S:g} s",
                  time.monotonic() - started < REFUSE_TIMEOUT_S, f"{finished.seconds:.1f} s")
    lines = [ln for ln in finished.stderr.splitlines() if ln.strip()]
    if outcome.check("one error line", len(lines) == 1 and "error: " in lines[0],
                     " | ".join(lines)[-400:] or "(stderr empty)"):
        for needle in needles:
            outcome.check(f"the line says {needle!r}", needle in lines[0], lines[0][:300])
    written = [str(p) for p in (out, *sweeps.cwd.iterdir()) if p.exists()]
    outcome.check("nothing written", not written and afile.read_text() == "mine\n",
                  ", ".join(written) or f"{afile} changed")
    outcome.label = "refused" if not outcome.failures else f"exit {finished.returncode}, badly"


class Campaigns:
    name = "campaigns"

    def draw(self, rng: random.Random) -> dict:
        return draw(rng)

    def unavailable(self, ctx: FaultContext) -> str:
        try:
            import pyarrow  # noqa: F401 - campaign tables are Parquet
        except ImportError:
            return "pyarrow is not installed (campaign results need it)"
        return ""

    def run(self, params: dict, ctx: FaultContext, fault_dir: Path, marker: str,
            domain: int) -> Outcome:
        sweeps = _Sweeps(fault_dir, marker, domain)
        outcome = Outcome("")
        variant = params["variant"]
        if variant == "resume_changed":
            _run_resume_changed(params, sweeps, outcome)
        elif variant == "signal":
            _run_signal(params, sweeps, outcome)
        elif variant == "full_disk":
            _run_full_disk(params, sweeps, outcome, ctx)
        else:
            _run_refused(params, sweeps, outcome)
        return outcome


KIND = Campaigns()
