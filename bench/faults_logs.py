"""Fault kind `logs`: a damaged MCAP given to `tethersim analyze` and `tethersim replay`.

The campaign makes one log once (a short run over ROS 2, the recorder's file, or --log) and
each fault damages a copy of it: truncated at a random point, bytes flipped, a range zeroed,
or one topic's schema replaced (a foreign type, a garbled definition, a schema encoding that is
not ros2msg).

Documented (tethersim --help, tether_sim/cli.py, tether_sim/replay.py, tether_sim/logs):
    analyze   exit 0 with metrics; a log that is not readable: exit 2 `tethersim: error:` (a
              LogError), any other failure exit 1 `tethersim: run failed:`; a truncated log is
              read up to the damage with a TruncatedLogWarning
    replay    exit 0 when every message went out; 1 when the log is truncated (it says only
              the messages before the damage were replayed) or refused (a foreign type on a
              TetherSim topic); 2 for a log that is not readable
Checked here, for both: the exit code is one of those, no traceback, a message when non-zero,
and a zero exit never hides the damage: analyze's metrics then equal the undamaged log's (or
it warned), replay sent every message of the undamaged log. Replay runs in a domain of the
campaign with --no-wait (nobody listens) and a time limit.
"""

from __future__ import annotations

import hashlib
import json
import random
import re
import shutil
from pathlib import Path

from bench.faults_base import FaultContext, Outcome, SHORT_RUN_S, exit_code_in, no_traceback
from bench.faults_procs import Finished, claimed_domain, cli_argv, fault_env, run_bounded
from bench.faults_runs import RunFolder, read_log, start_run

__all__ = ["KIND", "DamagedLogs", "damage", "baseline", "make_baseline_log"]

OPS = {"truncate": 3, "flip": 3, "zero": 2, "schema": 2}
SCHEMA_TOPICS = ("/tether/state", "/tether/command", "/tether/events")
SCHEMA_FAULTS = ("foreign_type", "garbled_definition", "wrong_encoding")
ANALYZE_TIMEOUT_S = 120.0
REPLAY_TIMEOUT_S = 60.0
DAMAGE_WORDS = re.compile(r"truncat|damag|incomplete|refus", re.I)
CRC_DEFECT = ("L1: the log reader does not check chunk CRCs, so a damaged chunk that still "
              "decompresses is analysed silently")


# ---- the baseline log ----------------------------------------------------------------------

def make_baseline_log(ctx: FaultContext) -> Path:
    """The MCAP of one short run over ROS 2 (made once per campaign)."""
    folder = ctx.work / "baseline"
    scenario = ctx.short_scenario(SHORT_RUN_S)
    with claimed_domain() as domain:
        runner = start_run(scenario, folder / "runs", domain, ctx.marker("baseline"), folder)
        with runner:
            code = runner.wait(180.0)
        run = RunFolder.find(folder / "runs")
        if code != 0 or run.state != "final" or run.log_path() is None:
            out, err = runner.text()
            raise RuntimeError(f"the baseline run failed (exit {code}, {run.state}): {err[-500:]}")
    return run.log_path()


def baseline(ctx: FaultContext) -> dict:
    """{path, sha256, messages, metrics}: the undamaged log and what analyze makes of it."""
    def build() -> dict:
        path = ctx.cache.get("baseline log path") or make_baseline_log(ctx)
        reading = read_log(path)
        if reading.verdict != "readable":
            raise RuntimeError(f"the baseline log {path} is not readable: {reading.detail}")
        analysis = _analyze(path, ctx.work / "baseline" / "analysis", ctx.marker("baseline"))
        if analysis[0].returncode != 0:
            raise RuntimeError(f"analyze of the baseline log failed: {analysis[0].stderr[-500:]}")
        digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
        ctx.cache.setdefault("notes", []).append(
            f"logs: baseline log {path} (sha256 {digest}..., {reading.messages} messages); "
            "pass it with --log to re-run a logs fault on the same bytes")
        return {"path": Path(path), "sha256": digest, "messages": reading.messages,
                "metrics": (analysis[1] or {}).get("metrics")}

    return ctx.once("baseline log", build)


# ---- damage ----------------------------------------------------------------------------------

def draw(rng: random.Random) -> dict:
    op = rng.choices(list(OPS), weights=list(OPS.values()))[0]
    params: dict = {"op": op}
    if op == "truncate":
        params["fraction"] = round(rng.random(), 4)
    elif op == "flip":
        params["count"] = rng.choice([1, 4, 32])
        params["seed"] = rng.randrange(1 << 30)
    elif op == "zero":
        params["at"] = round(rng.random(), 4)
        params["length"] = rng.choice([16, 256, 4096])
    else:
        params["topic"] = rng.choice(SCHEMA_TOPICS)
        params["how"] = rng.choice(SCHEMA_FAULTS)
    return params


def damage(source: Path, target: Path, params: dict) -> None:
    """Write a damaged copy of `source` to `target` as the drawn parameters say."""
    op = params["op"]
    if op == "schema":
        _replace_schema(source, target, params["topic"], params["how"])
        return
    data = bytearray(source.read_bytes())
    if op == "truncate":
        data = data[:int(params["fraction"] * len(data))]
    elif op == "flip":
        rng = random.Random(params["seed"])
        for _ in range(params["count"]):
            data[rng.randrange(len(data))] ^= rng.randrange(1, 256)
    elif op == "zero":
        at = int(params["at"] * len(data))
        data[at:at + params["length"]] = bytes(len(data[at:at + params["length"]]))
    target.write_bytes(bytes(data))


_FOREIGN = ("std_msgs/msg/String", b"string data\n")


def _replace_schema(source: Path, target: Path, topic: str, how: str) -> None:
    """Copy the log record by record with `topic`'s schema replaced."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with source.open("rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        metadata = [(m.name, dict(m.metadata)) for m in reader.iter_metadata()]
        records = list(reader.iter_messages(log_time_order=False))
    with target.open("wb") as out:
        writer = Writer(out)
        writer.start(profile=header.profile, library=header.library)
        schema_ids, channel_ids = {}, {}
        for schema, channel, message in records:
            if channel.id not in channel_ids:
                name, encoding, text = schema.name, schema.encoding, schema.data
                if channel.topic == topic:
                    name, encoding, text = _bad_schema(name, encoding, text, how)
                key = (name, encoding, text)
                if key not in schema_ids:
                    schema_ids[key] = writer.register_schema(name, encoding, text)
                channel_ids[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schema_ids[key],
                    dict(channel.metadata))
            writer.add_message(channel_ids[channel.id], message.log_time, message.data,
                               message.publish_time, message.sequence)
        for name, values in metadata:
            writer.add_metadata(name, values)
        writer.finish()


def _bad_schema(name: str, encoding: str, text: bytes, how: str) -> tuple[str, str, bytes]:
    if how == "foreign_type":
        return _FOREIGN[0], encoding, _FOREIGN[1]
    if how == "garbled_definition":  # same name; the first float64 and uint64 fields narrowed
        return name, encoding, text.replace(b"float64", b"float32", 1).replace(b"uint64",
                                                                                b"uint8", 1)
    return name, "jsonschema", text  # wrong_encoding


# ---- running and checking ------------------------------------------------------------------

def _analyze(log: Path, out: Path, marker: str) -> tuple[Finished, dict | None]:
    """The finished analyze and its metrics.json (None when it wrote none)."""
    finished = run_bounded(cli_argv("analyze", log, "--out", out), fault_env(marker), out.parent,
                           f"analyze-{out.name}", ANALYZE_TIMEOUT_S)
    try:
        document = json.loads((out / "metrics.json").read_text())
    except (OSError, ValueError):
        document = None
    return finished, document if isinstance(document, dict) else None


def _crc_mismatch(log: Path) -> bool:
    """True when a chunk of the log fails its CRC (what the project's reader does not check)."""
    from mcap.stream_reader import CRCValidationError
    from mcap.reader import SeekingReader

    try:
        with log.open("rb") as f:
            for _ in SeekingReader(f, validate_crcs=True).iter_messages():
                pass
    except CRCValidationError:
        return True
    except Exception:  # noqa: BLE001 - damaged otherwise: not this defect
        return False
    return False


def _replayed_count(finished: Finished) -> int | None:
    match = re.search(r"replayed (\d+) messages", finished.stdout)
    return int(match.group(1)) if match else None


def _error_line(finished: Finished) -> bool:
    return any(ln.startswith(("tethersim: error:", "tethersim: run failed:"))
               for ln in finished.stderr.splitlines())


def check_analyze(outcome: Outcome, finished: Finished, document, base: dict) -> str:
    """Checks of `tethersim analyze` on a damaged log; returns its verdict word. Exit 4 (a
    partial log, issue 20): metrics.json must say complete false and why."""
    no_traceback(outcome, finished, "analyze")
    exit_code_in(outcome, finished, {0, 1, 2, 4}, "analyze")
    metrics = (document or {}).get("metrics")
    if finished.returncode == 4:
        states = (document or {}).get("states") or {}
        marked = (document is not None and document.get("complete") is False
                  and (document.get("log_closed") is False or (states.get("missing") or 0) > 0))
        outcome.check("analyze: a partial log's metrics.json says complete false, and why",
                      marked, f"metrics.json: {json.dumps(document)[:300]}")
        outcome.check("analyze: says the log is partial", _error_line(finished),
                      finished.stderr[-300:])
        return "partial"
    if finished.returncode != 0:
        outcome.check("analyze: says why it failed", _error_line(finished), finished.stderr[-300:])
        return "refused"
    if metrics == base["metrics"]:
        return "harmless"
    outcome.check("analyze: a changed result comes with a warning",
                  bool(DAMAGE_WORDS.search(finished.stderr)),
                  "exit 0, metrics differ from the undamaged log's, nothing said: "
                  + _metrics_diff(metrics, base["metrics"]))
    return "recovered"


def _metrics_diff(a: dict | None, b: dict) -> str:
    if a is None:
        return "no metrics"
    keys = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    return ", ".join(f"{k}: {b.get(k)!r} -> {a.get(k)!r}" for k in keys[:4])[:300]


def check_replay(outcome: Outcome, finished: Finished, base: dict) -> str:
    no_traceback(outcome, finished, "replay")
    exit_code_in(outcome, finished, {0, 1, 2}, "replay")
    if finished.returncode != 0:
        said = _error_line(finished) or "replay: error" in finished.stderr
        outcome.check("replay: says why", said, finished.stderr[-300:])
        return "refused" if _replayed_count(finished) is None else "partial"
    count = _replayed_count(finished)
    outcome.check("replay: exit 0 only when every message went out", count == base["messages"],
                  f"replayed {count} of {base['messages']} and exit 0")
    return "complete"


class DamagedLogs:
    name = "logs"

    def draw(self, rng: random.Random) -> dict:
        return draw(rng)

    def unavailable(self, ctx: FaultContext) -> str:
        return ""

    def run(self, params: dict, ctx: FaultContext, fault_dir: Path, marker: str,
            domain: int) -> Outcome:
        base = baseline(ctx)
        log = fault_dir / base["path"].name
        damage(base["path"], log, params)
        outcome = Outcome("")
        analysis, document = _analyze(log, fault_dir / "analysis", marker)
        verdict_a = check_analyze(outcome, analysis, document, base)
        if outcome.failures and _crc_mismatch(log):  # the reader could have told
            outcome.known_defect = CRC_DEFECT
        replay = run_bounded(cli_argv("replay", log, "--no-wait", "--domain-id", domain),
                             fault_env(marker, domain), fault_dir, "replay", REPLAY_TIMEOUT_S)
        verdict_r = check_replay(outcome, replay, base)
        outcome.label = f"analyze {verdict_a}, replay {verdict_r}"
        if not outcome.failures:
            shutil.rmtree(fault_dir / "analysis", ignore_errors=True)
        return outcome


KIND = DamagedLogs()
