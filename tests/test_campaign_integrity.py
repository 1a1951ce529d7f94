"""A campaign is one campaign and loses nothing (issue 20, items 1-3), over the real command.

Each test is a row of the issue's table of defects measured by hand: --resume with a changed
spec mixed two campaigns into one table; SIGKILL / SIGTERM of the driver orphaned its pool
workers (alive 66 s later) and SIGTERM kept only some rows; `samples: 20000000` hung with
nothing written; a full disk with keep_logs lost every row and left `.mcap.part.part` files.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from small_disk import small_tmpfs

ROOT = Path(__file__).resolve().parents[1]
RETRIEVAL = ROOT / "config/scenarios/retrieval.yaml"


def _campaign(tmp_path: Path, name: str = "c", *, num: int = 4, extra: str = "",
              duration_orbits: float = 0.004, loop: str = "auto") -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"""
name: {name}
base_scenario: {RETRIEVAL}
overrides: {{run.duration_orbits: {duration_orbits}}}
parameters:
  - {{path: initial_state.theta_deg, kind: grid, start: 0.0, stop: 9.0, num: {num}}}
metrics: [max_tension_N, final_length_m]
output: {tmp_path / 'out'}
loop: {loop}
{extra}""")
    return path


def _sweep(*args, timeout: float = 240) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "tether_sim.campaign.cli", *map(str, args),
                           "--quiet"], capture_output=True, text=True, timeout=timeout,
                          cwd=ROOT)


def _rows(out: Path) -> pd.DataFrame:
    return pd.read_parquet(out / "results.parquet")


def _parts_rows(out: Path) -> pd.DataFrame:
    from tether_sim.campaign.results import read_parts

    return read_parts(out / "parts")


# ---- 1. a campaign is one campaign ----------------------------------------------------------
def test_resume_with_a_changed_spec_is_refused_naming_the_change(tmp_path):
    first = _campaign(tmp_path, "ok")
    done = _sweep(first, "--workers", "1")
    assert done.returncode == 0, done.stderr
    changed = _campaign(tmp_path, "ok", extra="seed: 0\n").read_text().replace(
        "run.duration_orbits: 0.004}", "run.duration_orbits: 0.004, run.control_period_s: 2.0}")
    (tmp_path / "ok_changed.yaml").write_text(changed)
    again = _sweep(tmp_path / "ok_changed.yaml", "--resume", "--workers", "1")
    assert again.returncode == 2, again.stderr
    assert "holds another campaign" in again.stderr, again.stderr
    assert "overrides.run.control_period_s added (2.0)" in again.stderr, again.stderr
    table = _rows(tmp_path / "out")  # untouched: one campaign, each case once
    assert len(table) == 4 and table["case_index"].is_unique
    assert table["campaign_fingerprint"].nunique() == 1
    manifest = json.loads((tmp_path / "out" / "campaign.json").read_text())
    assert manifest["fingerprint"] == table["campaign_fingerprint"][0]
    assert "control_period_s" not in (tmp_path / "out" / "campaign.yaml").read_text()
    # --overwrite replaces the campaign: the table then holds the new one alone
    over = _sweep(tmp_path / "ok_changed.yaml", "--overwrite", "--workers", "1")
    assert over.returncode == 0, over.stderr
    table = _rows(tmp_path / "out")
    assert len(table) == 4 and table["case_index"].is_unique
    assert set(table["campaign_fingerprint"]) == {
        json.loads((tmp_path / "out" / "campaign.json").read_text())["fingerprint"]}
    assert set(table["campaign_fingerprint"]) != {manifest["fingerprint"]}


def test_a_part_of_another_campaign_in_the_folder_is_refused_by_name(tmp_path):
    assert _sweep(_campaign(tmp_path, "one"), "--workers", "1").returncode == 0
    other = tmp_path / "two"
    other.mkdir()
    path = _campaign(other, "two", num=2)
    assert _sweep(path, "--workers", "1").returncode == 0
    stray = next((other / "out" / "parts").glob("part-*.parquet"))
    (tmp_path / "out" / "parts" / stray.name).write_bytes(stray.read_bytes())
    resumed = _sweep(_campaign(tmp_path, "one"), "--resume", "--workers", "1")
    assert resumed.returncode == 2, resumed.stderr
    assert stray.name in resumed.stderr and "mixes two campaigns" in resumed.stderr


def test_the_fingerprint_ignores_what_does_not_change_a_row(tmp_path):
    from tether_sim.campaign.spec import load_campaign

    a = load_campaign(_campaign(tmp_path, "a"), check=False)
    b = load_campaign(_campaign(tmp_path, "b", extra="description: another text\n"
                                "executor: {kind: local, workers: 3}\n"), check=False)
    c = load_campaign(_campaign(tmp_path, "c", num=5), check=False)
    assert a.fingerprint == b.fingerprint  # name, description, executor: the same rows
    assert a.fingerprint != c.fingerprint


# ---- 2. nothing lost: the driver's signals and death -----------------------------------------
def _children(pid: int) -> set[int]:
    """The processes whose parent is `pid` (from /proc/<n>/stat: its 4th field)."""
    out = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.add(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


def _start_long_sweep(tmp_path: Path) -> tuple[subprocess.Popen, Path, set[int]]:
    # 40 cases of one orbit in the Python loop: about 0.5 s each, 10 s on two workers
    path = _campaign(tmp_path, "long", num=40, duration_orbits=1.0, loop="python")
    proc = subprocess.Popen([sys.executable, "-m", "tether_sim.campaign.cli", str(path),
                             "--workers", "2", "--quiet"], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    parts = tmp_path / "out" / "parts"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not any(parts.glob("part-*.parquet")):
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.2)
    workers = _children(proc.pid)
    assert len(workers) >= 2, workers  # the pool's processes (and its resource tracker)
    return proc, path, workers


def _end(proc: subprocess.Popen, workers: set[int]) -> None:
    for pid in [proc.pid, *workers]:
        if _alive(pid):
            os.kill(pid, signal.SIGKILL)
    proc.wait(timeout=10)


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_the_driver_s_end_leaves_no_worker_and_resume_finishes(tmp_path, sig):
    proc, path, workers = _start_long_sweep(tmp_path)
    try:
        os.kill(proc.pid, sig)
        _, err = proc.communicate(timeout=60)
        deadline = time.monotonic() + 5.0  # "no process after a few seconds"
        while time.monotonic() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.1)
        assert not [w for w in workers if _alive(w)], "workers outlived the driver"
    finally:
        _end(proc, workers)
    kept = _parts_rows(tmp_path / "out")
    if sig == signal.SIGTERM:
        assert proc.returncode == 128 + signal.SIGTERM, err
        assert f"stopped by SIGTERM: {len(kept)} of 40 cases are in" in err, err
        assert "--resume" in err
    assert not list((tmp_path / "out").rglob(".*.tmp")), "a temporary file was left"
    resumed = _sweep(path, "--resume", "--workers", "2")
    assert resumed.returncode == 0, resumed.stderr
    table = _rows(tmp_path / "out")
    assert len(table) == 40 and list(table["case_index"]) == list(range(40))
    assert set(table["status"]) == {"ok"}
    assert f"{len(kept)} done before" in resumed.stdout or len(kept) == 0, resumed.stdout


# ---- 3. bounded before anything runs ---------------------------------------------------------
@pytest.mark.parametrize("extra, params, needle", [
    ("samples: 20000000\n", "  - {path: model.params.subsatellite_mass_kg, kind: random, "
     "distribution: uniform, params: {low: 400, high: 600}}\n",
     "80,000,000 cases (4 x 20,000,000 samples)"),
    ("", "  - {path: model.params.subsatellite_mass_kg, kind: grid, start: 300, stop: 700, "
     "num: 1000000}\n  - {path: initial_state.phi_deg, kind: grid, start: 0, stop: 1, "
     "num: 1000000}\n", "4,000,000,000,000 cases"),
], ids=["20M samples", "two 1e6 grids"])
def test_a_campaign_too_large_is_refused_before_anything_is_written(tmp_path, extra, params,
                                                                    needle):
    text = _campaign(tmp_path).read_text().replace(
        "metrics:", params + "metrics:").replace("seed:", "seed:") + extra
    path = tmp_path / "big.yaml"
    path.write_text(text)
    started = time.monotonic()
    done = _sweep(path, timeout=60)
    assert done.returncode == 2, done.stderr
    assert needle in done.stderr and "--max-cases" in done.stderr, done.stderr
    assert time.monotonic() - started < 30
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("kind", ["fifo", "dev zero", "50 MB"])
def test_a_campaign_file_that_is_not_a_small_regular_file_is_refused(tmp_path, kind):
    if kind == "fifo":
        path = tmp_path / "campaign.fifo"
        os.mkfifo(path)
    elif kind == "dev zero":
        path = Path("/dev/zero")
    else:
        path = tmp_path / "huge.yaml"
        path.write_text(_campaign(tmp_path).read_text() + "#" * 50_000_000 + "\n")
    done = _sweep(path, timeout=30)
    assert done.returncode == 2, done.stderr
    assert ("not a regular file" in done.stderr
            or "larger than 1,000,000 bytes" in done.stderr), done.stderr


def test_overflowing_distributions_and_ranges_are_named(tmp_path):
    from tether_base.errors import ScenarioError
    from tether_sim.campaign.spec import parse_campaign

    base = _campaign(tmp_path).read_text()
    lognormal = base.replace("metrics:", "  - {path: model.params.subsatellite_mass_kg, kind: "
                             "random, distribution: lognormal, params: {mean: 1000, sigma: 0.1}}"
                             "\nmetrics:") + "samples: 3\n"
    with pytest.raises(ScenarioError, match=r"lognormal mean = 1000.*709\.78"):
        parse_campaign(lognormal, None)
    wide = base.replace("start: 0.0, stop: 9.0", "start: -1e308, stop: 1e308")
    with pytest.raises(ScenarioError, match="spans more than a float holds"):
        parse_campaign(wide, None)
    # a grid end beyond the model's physical bound (tether_base.bounds: one turn either way)
    far = base.replace("start: 0.0, stop: 9.0", "start: 0.0, stop: 1e300")
    with pytest.raises(ScenarioError,
                       match=r"initial_state.theta_deg = 1e\+300 .*\[-360, 360\] deg"):
        parse_campaign(far, None)


def test_an_output_that_is_a_file_and_a_bad_scheduler_are_refused_before_any_folder(tmp_path):
    afile = tmp_path / "results.txt"
    afile.write_text("mine\n")
    path = _campaign(tmp_path)
    path.write_text(path.read_text().replace(f"output: {tmp_path / 'out'}", f"output: {afile}"))
    done = _sweep(path)
    assert done.returncode == 2 and "is a file, not a directory" in done.stderr, done.stderr
    assert afile.read_text() == "mine\n"
    for address in ("garbage", "tcp://nohost"):
        done = _sweep(_campaign(tmp_path), "--address", address)
        assert done.returncode == 2, done.stderr
        assert "argument --address" in done.stderr and "scheduler address" in done.stderr
    assert not (tmp_path / "out").exists()


# ---- 4. a full disk with keep_logs -----------------------------------------------------------
@pytest.fixture
def small_disk(tmp_path):
    with small_tmpfs(tmp_path / "small", 300) as mount:
        yield mount


def test_a_full_disk_with_keep_logs_keeps_every_completed_row_and_no_temporary(small_disk,
                                                                                tmp_path):
    path = _campaign(tmp_path, "disk", num=40, extra="keep_logs: true\n")
    out = small_disk / "out"
    done = _sweep(path, "--out", out, "--workers", "1")
    assert "Traceback" not in done.stderr, done.stderr
    leftovers = [p.name for p in out.rglob("*") if p.name.startswith(".")
                 and (".tmp" in p.name or ".part" in p.name)]
    assert not leftovers, leftovers
    rows = _parts_rows(out)
    assert len(rows) > 0, done.stderr  # before: parts/ empty, every row lost
    logs = {p.name for p in (out / "logs").glob("*.mcap")}
    for row in rows.itertuples():  # each row: its log on disk, or why not
        assert (row.log_file and Path(row.log_file).name in logs) or row.log_error, row
    missing_logs = int((rows["log_error"] != "").sum())
    assert missing_logs > 0  # the disk was too small for every log
    if len(rows) == 40:  # every row: exit 3, the missing logs counted
        assert done.returncode == 3, done.stderr
        assert f"{missing_logs} of 40 run logs could not be written" in done.stderr
    else:
        assert done.returncode == 1, done.stderr
        assert "the disk is full" in done.stderr and f"{len(rows)} of 40 cases" in done.stderr
