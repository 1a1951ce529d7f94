"""Fault kind `inputs`: a bad command-line value, environment variable or log path (issue 20).

Documented (tether_sim/cli_args.py, tethersim --help, docs/usage.md): every option is checked
while argparse parses it, so a bad value ends the command before anything starts: exit 2 and
one line `tethersim: error: argument --rate: ...` (`... environment variable ROS_DOMAIN_ID:
...` for the environment); a log that is not a regular file is refused at once (exit 2, one
line); `analyze` / `export` of a cut log exit 4 (the metrics or the table of the part read,
metrics.json `complete: false`), or 2 when nothing of the run is left in it.

Variants:
  option    run / replay / analyze / export / sweep with one option set to a drawn bad value
            (negative, 0, nan, inf, 1e-300, 1e300, empty, text, a file for a folder, ...),
            written `--opt VALUE` or `--opt=VALUE`: exit 2 within 15 s, exactly one line
            `tethersim: error: argument --opt...`, nothing written (no run folder, no table,
            no campaign folder, the current folder left empty, a file named stays as it was)
  env       ROS_DOMAIN_ID set to a bad value for run or replay: the same, the line naming it
  log_path  analyze / export / replay of a FIFO, /dev/zero, a directory, or a run folder whose
            log is a FIFO: exit 2 within 15 s, one `tethersim: error:` line
  cut_log   analyze / export of the logs kind's baseline log cut at a drawn fraction: exit 4
            with metrics.json complete false, log_closed false and its state counts equal to
            what the reader finds (export: that many rows), or exit 2 when the reader finds no
            state in it; never a traceback
"""

from __future__ import annotations

import json
import os
import random
from pathlib import Path

from bench.faults_base import FaultContext, Outcome, exit_code_in, no_traceback, one_error_line
from bench.faults_procs import REPO, cli_argv, fault_env, run_bounded

__all__ = ["KIND", "BadInputs", "BAD_VALUES", "OPTIONS"]

PARSE_TIMEOUT_S = 15.0  # "at once": a refused value starts nothing
CUT_TIMEOUT_S = 120.0
SCENARIO = REPO / "config" / "scenarios" / "retrieval.yaml"
REPO_LOG = REPO / "tests" / "faults" / "baseline_retrieval.mcap"

# bad values by what an option takes (tether_sim/cli_args.py); each is refused by its type
BAD_VALUES = {
    "timeout": ("-1", "0", "nan", "inf", "-inf", "1e300", "1e10", "", "abc", "-1e-300"),
    "wait": ("-1", "nan", "inf", "-inf", "1e300", "1e10", "", "abc", "-1e-300"),
    "rate": ("-1", "nan", "inf", "-inf", "1e-300", "1e-7", "1e300", "", "abc"),
    "domain": ("-1", "233", "1e300", "1.5", "", "abc", "nan", "99999999999999999999"),
    "count": ("0", "-1", "1.5", "nan", "inf", "1e300", "", "abc"),
    "address": ("garbage", "tcp://nohost", "", "tcp://host:", "http://127.0.0.1:8786"),
    "folder": ("<file>", ""),  # --out: a folder, never a file; an empty path is none
    "table": ("<directory>", "", "<file>/x"),  # export's output file
    "topic": ("", "not a topic!"),  # a ROS topic name
}
# command -> option -> what it takes
OPTIONS = {
    "run": {"--timeout": "timeout", "--domain-id": "domain", "--out": "folder"},
    "replay": {"--rate": "rate", "--wait-for-subscribers": "wait", "--domain-id": "domain",
               "--topics": "topic"},
    "analyze": {"--out": "folder"},
    "export": {"--csv": "table", "--parquet": "table"},
    "sweep": {"--workers": "count", "--max-cases": "count", "--address": "address",
              "--out": "folder"},
}
ENV_VALUES = ("abc", "-1", "233", "1e300", "1.5", " ", "nan")
LOG_PATHS = ("fifo", "dev_zero", "directory", "run_folder_fifo")
VARIANTS = {"option": 6, "env": 1, "log_path": 2, "cut_log": 2}
# a small valid campaign for the sweep's options (it runs only if an option is let through)
_CAMPAIGN = """name: inputs
base_scenario: {base}
overrides: {{run.duration_orbits: 0.004}}
parameters:
  - {{path: initial_state.theta_deg, kind: grid, start: 0.0, stop: 9.0, num: 2}}
metrics: [max_tension_N]
output: {out}
"""


def draw(rng: random.Random) -> dict:
    variant = rng.choices(list(VARIANTS), weights=list(VARIANTS.values()))[0]
    params: dict = {"variant": variant}
    if variant == "option":
        params["command"] = rng.choice(sorted(OPTIONS))
        params["option"] = rng.choice(sorted(OPTIONS[params["command"]]))
        params["value"] = rng.choice(BAD_VALUES[OPTIONS[params["command"]][params["option"]]])
        params["form"] = rng.choice(["separate", "equals"])
    elif variant == "env":
        params["command"] = rng.choice(["run", "replay"])
        params["value"] = rng.choice(ENV_VALUES)
    elif variant == "log_path":
        params["command"] = rng.choice(["analyze", "export", "replay"])
        params["path"] = rng.choice(LOG_PATHS)
    else:
        params["command"] = rng.choice(["analyze", "export"])
        params["fraction"] = round(rng.random(), 4)
    return params


# ---- building the command --------------------------------------------------------------------

class _Place:
    """The fault's folders: what a refused command must leave as it was."""

    def __init__(self, fault_dir: Path):
        self.cwd = fault_dir / "cwd"  # the command's current folder: stays empty
        self.cwd.mkdir(parents=True, exist_ok=True)
        self.afile = fault_dir / "a_file"
        self.afile.write_text("mine\n")
        self.adir = fault_dir / "a_dir"
        self.adir.mkdir(exist_ok=True)
        self.outputs = [fault_dir / n for n in ("runs", "analysis", "table.csv", "campaign")]

    def value(self, text: str) -> str:
        return text.replace("<file>", str(self.afile)).replace("<directory>", str(self.adir))

    def left(self) -> list[str]:
        """What a refused command wrote: every path that must not exist or must not change."""
        found = [str(p) for p in self.outputs if p.exists()]
        found += [str(p) for p in self.cwd.iterdir()]
        found += [str(p) for p in self.adir.iterdir()]
        if not self.afile.is_file() or self.afile.read_text() != "mine\n":
            found.append(f"{self.afile} changed")
        found += [str(p) for p in self.afile.parent.glob("a_*.partial")]
        return found


def _base_args(command: str, place: _Place, fault_dir: Path, skip: str = "") -> list[str]:
    """The command's valid arguments, without option `skip` (the one made bad)."""
    if command == "run":
        args = [str(SCENARIO), "--inprocess", "--quiet"]  # let through, it runs in process
        return args + ([] if skip == "--out" else ["--out", str(place.outputs[0])])
    if command == "replay":  # --no-wait and --wait-for-subscribers exclude each other
        return [str(REPO_LOG)] + ([] if skip == "--wait-for-subscribers" else ["--no-wait"])
    if command == "analyze":
        return [str(REPO_LOG)] + ([] if skip == "--out" else ["--out", str(place.outputs[1])])
    if command == "export":
        return [str(REPO_LOG)] + ([] if skip in ("--csv", "--parquet")
                                  else ["--csv", str(place.outputs[2])])
    campaign = fault_dir / "campaign.yaml"
    campaign.write_text(_CAMPAIGN.format(base=SCENARIO, out=place.outputs[3]))
    return [str(campaign), "--quiet", "--workers", "1"] if skip != "--workers" \
        else [str(campaign), "--quiet"]


def _option_argv(params: dict, place: _Place, fault_dir: Path) -> list[str]:
    option, value = params["option"], place.value(params["value"])
    bad = [f"{option}={value}"] if params["form"] == "equals" else [option, value]
    return [params["command"], *_base_args(params["command"], place, fault_dir, option), *bad]


# ---- checks ----------------------------------------------------------------------------------

def check_parse_refusal(outcome: Outcome, finished, needle: str, place: _Place) -> None:
    """Exit 2 at once, one `tethersim: error: <needle>...` line, nothing written."""
    no_traceback(outcome, finished, "the command")
    exit_code_in(outcome, finished, {2}, "a bad value")
    line = one_error_line(finished)
    if outcome.check("one line 'tethersim: error: ...'", line is not None,
                     finished.stderr.strip()[-400:] or "(stderr empty)"):
        outcome.check(f"the line names {needle!r}", line.startswith(f"tethersim: error: {needle}")
                      if needle.startswith("argument") else needle in line, line[:300])
    left = place.left()
    outcome.check("nothing written", not left, "; ".join(left)[:300])


def _label(outcome: Outcome, finished) -> str:
    if outcome.failures:
        return "timed out" if finished.timed_out else f"exit {finished.returncode}, badly"
    return "refused"


class BadInputs:
    name = "inputs"

    def draw(self, rng: random.Random) -> dict:
        return draw(rng)

    def unavailable(self, ctx: FaultContext) -> str:
        return "" if REPO_LOG.is_file() else f"{REPO_LOG} is missing"

    def run(self, params: dict, ctx: FaultContext, fault_dir: Path, marker: str,
            domain: int) -> Outcome:
        if params["variant"] == "cut_log":
            return _run_cut_log(params, ctx, fault_dir, marker)
        place = _Place(fault_dir)
        env = fault_env(marker, domain)
        if params["variant"] == "option":
            argv, needle = _option_argv(params, place, fault_dir), f"argument {params['option']}"
        elif params["variant"] == "env":
            env["ROS_DOMAIN_ID"] = params["value"]
            argv = [params["command"], *_base_args(params["command"], place, fault_dir)]
            needle = "ROS_DOMAIN_ID"
        else:
            argv = _log_path_argv(params, place, fault_dir)
            needle = {"directory": "directory", "analyze directory": "holds 0 .mcap logs"}.get(
                f"{params['command']} {params['path']}" if params["command"] == "analyze"
                and params["path"] == "directory" else params["path"], "not a regular file")
        finished = run_bounded(cli_argv(*argv), env, fault_dir, params["command"],
                               PARSE_TIMEOUT_S, cwd=place.cwd)
        outcome = Outcome("")
        check_parse_refusal(outcome, finished, needle, place)
        outcome.label = _label(outcome, finished)
        return outcome


def _log_path_argv(params: dict, place: _Place, fault_dir: Path) -> list[str]:
    kind = params["path"]
    if kind == "dev_zero":
        path = Path("/dev/zero")
    elif kind == "directory":
        path = fault_dir / "empty_dir"
        path.mkdir(exist_ok=True)
    else:
        folder = fault_dir / ("run_folder" if kind == "run_folder_fifo" else "fifo_dir")
        folder.mkdir(exist_ok=True)
        fifo = folder / "retrieval.mcap"
        if not fifo.exists():
            os.mkfifo(fifo)
        path = folder if kind == "run_folder_fifo" else fifo
    if kind == "run_folder_fifo" and params["command"] != "analyze":
        path = path / "retrieval.mcap"  # only analyze takes a run folder
    extra = {"analyze": ["--out", str(place.outputs[1])], "replay": ["--no-wait"],
             "export": ["--csv", str(place.outputs[2])]}[params["command"]]
    return [params["command"], str(path), *extra]


# ---- a cut log ---------------------------------------------------------------------------------

def _run_cut_log(params: dict, ctx: FaultContext, fault_dir: Path, marker: str) -> Outcome:
    from bench.faults_logs import baseline
    from bench.faults_runs import read_log

    source = baseline(ctx)["path"]
    data = source.read_bytes()
    cut = fault_dir / "cut.mcap"
    cut.write_bytes(data[:int(params["fraction"] * len(data))])
    states = len(read_log(cut).states)  # what the project's reader finds before the cut
    out = fault_dir / ("analysis" if params["command"] == "analyze" else "table.csv")
    argv = ([params["command"], cut, "--out", out] if params["command"] == "analyze"
            else [params["command"], cut, "--csv", out])
    finished = run_bounded(cli_argv(*argv), fault_env(marker), fault_dir, params["command"],
                           CUT_TIMEOUT_S, cwd=fault_dir)
    outcome = Outcome(f"exit {finished.returncode}")
    no_traceback(outcome, finished, params["command"])
    allowed = {4} if states else {2, 4}
    exit_code_in(outcome, finished, allowed, f"{params['command']} of a log cut with "
                 f"{states} states readable")
    outcome.check("an error line says why", any(
        ln.startswith("tethersim: error: ") for ln in finished.stderr.splitlines()),
        finished.stderr.strip()[-300:])
    if params["command"] == "analyze":
        _check_partial_metrics(outcome, out / "metrics.json", states, finished.returncode)
    elif finished.returncode == 4:
        rows = (len(out.read_text().splitlines()) - 1) if out.is_file() else None
        outcome.check("export: the table holds the states read", rows == states,
                      f"{rows} rows, {states} states readable")
    outcome.label = f"exit {finished.returncode}" + (", badly" if outcome.failures else "")
    return outcome


def _check_partial_metrics(outcome: Outcome, path: Path, states: int, code) -> None:
    if not path.exists():
        outcome.check("analyze: metrics.json of the part read", code != 4, f"no {path}")
        return
    try:
        metrics = json.loads(path.read_text())
    except ValueError as exc:
        outcome.check("analyze: metrics.json is JSON", False, str(exc))
        return
    counts = metrics.get("states") or {}
    outcome.check("analyze: metrics.json says complete: false, log_closed: false",
                  metrics.get("complete") is False and metrics.get("log_closed") is False,
                  f"complete {metrics.get('complete')!r}, log_closed {metrics.get('log_closed')!r}")
    outcome.check("analyze: metrics.json counts the states read", counts.get("in_log") == states,
                  f"in_log {counts.get('in_log')!r}, {states} states readable")
    expected = counts.get("expected")
    outcome.check("analyze: missing = expected - in_log",
                  expected is None or counts.get("missing") == expected - states,
                  f"{counts}")


KIND = BadInputs()
