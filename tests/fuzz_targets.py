"""Fuzz targets (issue 20, item 6): one per parser, each a plain function of one input.

The property of every target: the input parses, or the parser raises the project's own error
(ScenarioError / ParameterError, LogError, CdrError, argparse's SystemExit(2)) and nothing
else, within TIME_LIMIT_S and MEMORY_LIMIT_MB. Any other exception propagates with its own
traceback; a hang becomes BoundExceeded. The strategies next to each target make its inputs
from the project's real files (scenarios, campaigns, a small log of a real run, the real
command-line options) with odd values put in, so the inputs get past the first checks.

Inputs are small recipes (a base file and edits) rendered by the target, so a shrunk failing
example reads as "this file with that value at that path". Paths a recipe names as
WsPath('fifo') etc. are files of the Workspace (a FIFO, a directory, /dev/zero, ...).

Used by tests/test_fuzz.py (2,000 examples each, derandomized) and bench/fuzz.py (long runs).
"""

from __future__ import annotations

import contextlib
import copy
import functools
import io
import math
import os
import resource
import shutil
import signal
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import yaml
from hypothesis import strategies as st

REPO = Path(__file__).resolve().parents[1]
SCENARIO_DIR = REPO / "config/scenarios"
CAMPAIGN_DIR = REPO / "config/campaigns"
SCENARIOS = sorted(p.name for p in SCENARIO_DIR.glob("*.yaml"))
CAMPAIGNS = sorted(p.name for p in CAMPAIGN_DIR.glob("*.yaml"))

# Hypothesis deadline per example: the slowest, `analyze` with its figures, takes 0.5 s alone
# and several times that on a loaded 2-core machine; a generous deadline is never flaky
DEADLINE_MS = 10_000
TIME_LIMIT_S = 15.0  # a hang is stopped here (SIGALRM) and reported where it hung
# address space one example may add (RLIMIT_AS), so no input can take the machine's memory:
# the loaders may compile a model (numba: LLVM aborts the process when it gets no memory), the
# CLI's export uses pyarrow (its allocator reserves 1 GiB at a time); the decoders need little,
# and a small limit makes an input that grows without bound fail fast
MEMORY_LIMIT_MB = {"scenario": 1024, "campaign": 1024, "cdr": 128, "mcap": 128, "cli": 2048}


# -- the bounds and the property ---------------------------------------------------------------

class BoundExceeded(AssertionError):
    """An input took longer than TIME_LIMIT_S (a hang)."""


class _Alarm(BaseException):
    """Not an Exception: no parser's `except Exception` can take it for a parse error."""


def _address_space() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[0]) * resource.getpagesize()


@contextlib.contextmanager
def bounded(time_limit_s: float = TIME_LIMIT_S, memory_mb: int = 1024):
    """At most `time_limit_s` of wall time and `memory_mb` more address space inside."""
    armed = [True]

    def ring(signum, frame):
        if armed[0]:
            raise _Alarm()

    old_handler = signal.signal(signal.SIGALRM, ring)
    old_limit = resource.getrlimit(resource.RLIMIT_AS)
    cap = _address_space() + (memory_mb << 20)
    if old_limit[1] != resource.RLIM_INFINITY:
        cap = min(cap, old_limit[1])
    resource.setrlimit(resource.RLIMIT_AS, (cap, old_limit[1]))
    signal.setitimer(signal.ITIMER_REAL, time_limit_s)
    try:
        yield
    except _Alarm as alarm:
        raise BoundExceeded(f"no answer within {time_limit_s:g} s") from alarm
    finally:
        armed[0] = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        resource.setrlimit(resource.RLIMIT_AS, old_limit)
        signal.signal(signal.SIGALRM, old_handler)


def holds(allowed: tuple[type[BaseException], ...], fn: Callable, *args, **kwargs):
    """fn(*args, **kwargs): its result, or None if it raised one of `allowed`. Any other
    exception is the failure and propagates as it was raised."""
    try:
        return fn(*args, **kwargs)
    except allowed:
        return None


def fuzz_target(name: str) -> Callable:
    """The target within the bounds; warnings and output silenced (not part of the property:
    the mcap library prints schemas it cannot parse)."""
    def wrap(fn: Callable) -> Callable:
        @functools.wraps(fn)
        def bounded_target(inp):
            with bounded(memory_mb=MEMORY_LIMIT_MB[name]), warnings.catch_warnings(), \
                    contextlib.redirect_stdout(io.StringIO()), \
                    contextlib.redirect_stderr(io.StringIO()):
                warnings.simplefilter("ignore")
                return fn(inp)

        return bounded_target

    return wrap


def scenario_errors() -> tuple:
    from tether_base.errors import ParameterError, ScenarioError

    return (ScenarioError, ParameterError)


# -- odd values ----------------------------------------------------------------------------------

class Raw(str):
    """YAML written into the text as is, unquoted: `1e-12` (a str in YAML 1.1), `.NaN`, tags."""

    def __repr__(self) -> str:
        return f"Raw({str.__repr__(self)})"


class WsPath(str):
    """A file of the Workspace by name ('fifo', 'dir', 'zero', ...), resolved when rendered."""

    def __repr__(self) -> str:
        return f"WsPath({str.__repr__(self)})"


ODD_NUMBERS = (0, -0.0, 1, -1, 0.5, 1e-12, 1e-300, -1e-300, 5e-324, 1e300, -1e300,
               1.7976931348623157e308, math.nan, math.inf, -math.inf, 2**31, 2**53 + 1, 2**63,
               2**64, -2**63 - 1, 10**400, -10**400, 7, 100, 1e6, 86400)
RAW_SPELLINGS = (
    ".nan", ".NaN", "nan", "NaN", ".inf", "-.inf", "+.inf", "inf", "-Infinity", "1e-12", "1E3",
    "1e400", "-1e400", "1.0e-12", "0x1F", "0o17", "0b11", "1_000", "190:20:30", "1:30",
    "2001-12-14", "2001-12-14T21:59:43.10-05:00", "~", "null", "yes", "No", "on", "off",
    "!!binary aGVsbG8=", "!!float '1'", "!!int '0x10'", "!!str 3", "!!set {a, b}",
    "!!omap [a: 1, b: 2]", "!!pairs [a: 1]", "!!python/object/apply:os.getpid []",
    "!!timestamp 2001-12-14", '"\\ud800"', '"\\0"', '"\\x85\\u2028"', '"\\U0001F600"',
    "[[[[[]]]]]", "{a: [1, {b: null}]}", "'unterminated", "[1, 2", "{a: 1", "&a 1", "*a",
    "!<tag:yaml.org,2002:int> 5", "!custom 1", "? [1, 2]", "- x", "|\n  block", "@at", "`tick",
    "%percent", "1 # comment", "a: b: c", "\t1",
)
ODD_STRINGS = ("", " ", "x" * 300, "a/b", "../../../etc/passwd", "\x00", "é", "ü" * 50, "\u202e",
               "lyapunov", "dumbbell3d", "external", "lqr", "none", "zero", "clip", "free_run",
               "tension", "/tether/state", "/tether/command/x", "grid", "random", "normal")
KEY_NAMES = ("name", "params", "model", "run", "controller", "initial_state", "theta_deg", "r_m",
             "duration_s", "duration_orbits", "control_period_s", "path", "kind", "values",
             "start", "stop", "num", "distribution", "mean", "std", "samples", "topics", "node")


@functools.cache
def _leaf_pool() -> tuple:
    """Every scalar of the real scenario and campaign files: plausible values of every type,
    moved to other places (a mass where an angle was, a file name where a number was)."""
    seen: list = []
    for folder, names in ((SCENARIO_DIR, SCENARIOS), (CAMPAIGN_DIR, CAMPAIGNS)):
        for name in names:
            stack = [yaml.safe_load((folder / name).read_text())]
            while stack:
                node = stack.pop()
                if isinstance(node, dict):
                    stack.extend(node.values())
                elif isinstance(node, list):
                    stack.extend(node)
                elif node not in seen and not isinstance(node, str) or (
                        isinstance(node, str) and len(node) < 40 and node not in seen):
                    seen.append(node)
    return tuple(sorted(seen, key=repr))


odd_keys = st.one_of(st.sampled_from(KEY_NAMES), st.text(max_size=8), st.integers(-3, 3),
                     st.none(), st.booleans(), st.floats(allow_nan=False, width=16),
                     st.sampled_from(RAW_SPELLINGS[:12]).map(Raw))


@functools.cache
def odd_scalars() -> st.SearchStrategy:
    return st.one_of(
        st.sampled_from(ODD_NUMBERS), st.sampled_from(RAW_SPELLINGS).map(Raw),
        st.sampled_from(_leaf_pool()), st.floats(), st.integers(), st.text(max_size=12),
        st.sampled_from(ODD_STRINGS), st.booleans(), st.none())


@functools.cache
def odd_values() -> st.SearchStrategy:
    return st.recursive(
        odd_scalars(),
        lambda inner: st.lists(inner, max_size=4) | st.dictionaries(odd_keys, inner, max_size=4),
        max_leaves=8)


# -- documents: a real file's mapping with edits at random paths ---------------------------------

@dataclass(frozen=True)
class Edit:
    """One change at `path` (keys and list indices from the top of the document).

    op: 'set' (the node becomes value), 'scale' (a number times value), 'delete', 'rename'
    (the key becomes value), 'add' (value = (key, item) into the mapping at path, or item
    appended to the list).
    """

    path: tuple
    op: str
    value: Any = None


def node_paths(doc) -> tuple[tuple, ...]:
    """The path of every node below the top (depth first), then the top itself."""
    out: list[tuple] = []

    def walk(node, path):
        items = node.items() if isinstance(node, dict) else (
            enumerate(node) if isinstance(node, list) else ())
        for key, child in items:
            out.append(path + (key,))
            walk(child, path + (key,))

    walk(doc, ())
    return tuple(out) + ((),)


def _parent(doc, path: tuple):
    """(container, key) of the node at `path`, or None when an earlier edit removed it."""
    node = doc
    for key in path[:-1]:
        try:
            node = node[key]
        except (KeyError, IndexError, TypeError):
            return None
    if not isinstance(node, (dict, list)):
        return None
    if isinstance(node, dict) and path[-1] not in node:
        return None
    if isinstance(node, list) and not (isinstance(path[-1], int) and path[-1] < len(node)):
        return None
    return node, path[-1]


def _scaled(value, factor):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return factor
    try:
        return value * factor
    except OverflowError:
        return math.inf


def apply_edits(doc, edits: tuple[Edit, ...]):
    """The document with the edits applied (edits whose path is gone are skipped)."""
    doc = copy.deepcopy(doc)
    for e in edits:
        if not e.path:
            if e.op in ("set", "scale"):
                doc = e.value if e.op == "set" else _scaled(doc, e.value)
            continue
        found = _parent(doc, e.path)
        if found is None:
            continue
        parent, key = found
        if e.op == "set":
            parent[key] = e.value
        elif e.op == "scale":
            parent[key] = _scaled(parent[key], e.value)
        elif e.op == "delete":
            del parent[key]
        elif e.op == "rename" and isinstance(parent, dict):
            try:
                parent[e.value] = parent.pop(key)
            except TypeError:  # an unhashable key
                pass
        elif e.op == "add":
            target = parent[key]
            if isinstance(target, dict):
                target[e.value[0]] = e.value[1]
            elif isinstance(target, list):
                target.append(e.value[1])
    return doc


def render(doc, ws: "Workspace | None" = None) -> str:
    """YAML text of `doc`; Raw values are spelled as given, WsPath values resolved."""
    raws: dict[str, str] = {}

    def swap(value):
        if isinstance(value, Raw):
            token = f"RAWTOKEN{len(raws)}Q"
            raws[token] = str(value)
            return token
        if isinstance(value, WsPath):
            return str(ws.path(value)) if ws is not None else str(value)
        if isinstance(value, dict):
            return {swap(k): swap(v) for k, v in value.items()}
        if isinstance(value, list):
            return [swap(v) for v in value]
        return value

    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml's: 4 x faster
    text = yaml.dump(swap(doc), Dumper=dumper, sort_keys=False, allow_unicode=True,
                     width=1 << 20)
    for token in sorted(raws, key=len, reverse=True):  # RAWTOKEN10Q before RAWTOKEN1Q
        text = text.replace(token, raws[token])
    return text


_DOCS: dict[Path, Any] = {}


def base_doc(path: Path):
    if path not in _DOCS:
        _DOCS[path] = yaml.safe_load(path.read_text())
    return _DOCS[path]


_PATHS: dict[Path, tuple] = {}


def _paths_of(path: Path) -> tuple:
    if path not in _PATHS:
        _PATHS[path] = node_paths(base_doc(path))
    return _PATHS[path]


@functools.cache
def edits(folder: Path, name: str, values: st.SearchStrategy, max_edits: int = 3):
    """1 to max_edits edits at paths of the real file folder/name."""
    paths = _paths_of(folder / name)
    factors = st.sampled_from((-1, 0, 1e-300, 1e300, 10, 0.1, 1.0000001, 2**64, math.nan))
    one = st.one_of(
        st.builds(Edit, st.sampled_from(paths), st.just("set"), values),
        st.builds(Edit, st.sampled_from(paths), st.just("scale"), factors),
        st.builds(Edit, st.sampled_from(paths), st.just("delete")),
        st.builds(Edit, st.sampled_from(paths), st.just("rename"), odd_keys),
        st.builds(Edit, st.sampled_from(paths), st.just("add"), st.tuples(odd_keys, values)),
    )
    return st.lists(one, min_size=1, max_size=max_edits).map(tuple)


@dataclass(frozen=True)
class TextEdit:
    """Raw text surgery at `at` (taken modulo the length): 'delete' `n` characters, 'insert'
    `text`, 'indent' the line by `n` spaces, 'line' (the line repeated), 'dropline'."""

    op: str
    at: int
    n: int = 1
    text: str = ""


def apply_text_edits(text: str, ops: tuple[TextEdit, ...]) -> str:
    for e in ops:
        at = e.at % (len(text) + 1)
        if e.op == "delete":
            text = text[:at] + text[at + e.n:]
        elif e.op == "insert":
            text = text[:at] + e.text + text[at:]
        else:
            start = text.rfind("\n", 0, at) + 1
            end = text.find("\n", at)
            end = len(text) if end < 0 else end + 1
            if e.op == "dropline":
                text = text[:start] + text[end:]
                continue
            extra = " " * (e.n % 9) if e.op == "indent" else text[start:end]
            text = text[:start] + extra + text[start:]
    return text


text_edits = st.lists(st.one_of(
    st.builds(TextEdit, st.just("delete"), st.integers(0, 1 << 16), st.integers(1, 40)),
    st.builds(TextEdit, st.just("insert"), st.integers(0, 1 << 16), st.just(0),
              st.one_of(st.text(max_size=10), st.sampled_from(RAW_SPELLINGS),
                        st.sampled_from((":", "\n", "- ", "\t", "{", "[", "'", '"', "#", "&a ",
                                         "*a", "<<: ", "!!", "\ufeff", "\x00", "\r")))),
    st.builds(TextEdit, st.just("indent"), st.integers(0, 1 << 16), st.integers(1, 8)),
    st.builds(TextEdit, st.just("line"), st.integers(0, 1 << 16)),
), min_size=1, max_size=4).map(tuple)


RUN_ID = "f0220000000000000000000000000020"  # fixed: the workspace's files are the same every time
ENCODINGS = ("utf-8", "utf-8-sig", "utf-16", "utf-32", "latin-1", "cp1252")


# -- the workspace: odd files, a small real log ----------------------------------------------------

class Workspace:
    """Files the inputs name: odd ones (a FIFO, a directory, a link to /dev/zero, a missing
    file, a file over the scenario size limit) and real ones (a scenario, a campaign, a small
    log of a real in-process run, written by the project's writer; one zstd chunk, and the
    same messages with an event in several uncompressed chunks)."""

    ODD = ("fifo", "dir", "zero", "missing", "big", "binary", "empty", "spaced")

    def __init__(self, root: Path):
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        r = self.root
        self._paths = {"zero": r / "zero", "missing": r / "no such file.yaml",
                       "dir": r / "a directory", "fifo": r / "fifo", "big": r / "big.yaml",
                       "binary": r / "binary.yaml", "empty": r / "empty.yaml",
                       "spaced": r / "dir with spaces é" / "retrieval copy.yaml",
                       "scenario": r / "retrieval.yaml", "campaign": r / "campaign.yaml",
                       "log": r / "run.mcap", "chunks": r / "chunks.mcap",
                       "outdir": r / "out", "outfile": r / "out.txt",
                       "newdir": r / "new" / "deeper", "scratch": r / "scratch"}
        p = self._paths
        p["dir"].mkdir(exist_ok=True)
        p["outdir"].mkdir(exist_ok=True)
        p["scratch"].mkdir(exist_ok=True)
        if not p["fifo"].exists():
            os.mkfifo(p["fifo"])
        if not p["zero"].is_symlink():  # never /dev/zero itself: a path a command may replace
            p["zero"].symlink_to("/dev/zero")
        p["big"].write_text("# padding\n" * 110_000)
        p["binary"].write_bytes(bytes(range(256)) * 8)
        p["empty"].write_bytes(b"")
        p["spaced"].parent.mkdir(exist_ok=True)
        shutil.copy(SCENARIO_DIR / "retrieval.yaml", p["spaced"])
        shutil.copy(SCENARIO_DIR / "retrieval.yaml", p["scenario"])
        p["campaign"].write_text(render(base_doc(CAMPAIGN_DIR / "retrieval_montecarlo.yaml")
                                        | {"base_scenario": str(p["scenario"])}))
        self._write_logs()
        self.log_bytes = {k: p[k].read_bytes() for k in ("log", "chunks")}

    def path(self, name: str) -> Path:
        """A workspace file by name, or 'real/<file>': a scenario of config/scenarios."""
        if name.startswith("real/"):
            return SCENARIO_DIR / name[5:]
        return self._paths[name]

    def scratch(self, name: str) -> Path:
        return self._paths["scratch"] / name

    def _write_logs(self) -> None:
        from tether_base.scenario import load_scenario
        from tether_sim.inprocess import run_inprocess
        from tether_sim.logs import McapLogWriter, open_log
        from tether_sim.logs.command_publishers import COMMAND_PUBLISHERS_METADATA, PublisherRuns
        from tether_sim.recording import write_record_log

        scenario = load_scenario(self._paths["scenario"], run_id=RUN_ID)
        log = self._paths["log"]
        log.unlink(missing_ok=True)
        write_record_log(run_inprocess(scenario, n_steps=12), scenario, log)
        messages = list(open_log(log).raw_messages())
        self.raw_messages = tuple((m.topic, m.type_name, m.data) for m in messages)
        runs = PublisherRuns()
        chunks = self._paths["chunks"]
        chunks.unlink(missing_ok=True)
        with McapLogWriter(chunks, compression="none", chunk_size=1024) as w:
            w.add_scenario(scenario.source_yaml)
            for topic, type_name in dict((t, n) for t, n, _ in self.raw_messages).items():
                w.add_topic(topic, type_name)
            w.add_topic("/tether/events", "tether_msgs/msg/Event")
            for k, m in enumerate(messages):
                w.write(m.topic, m.data, m.log_time_ns)
                if m.topic == "/tether/command":
                    runs.add("lyapunov" if k % 7 else "other")
            # every field: the writer encodes a dict without `values` as its dict.values
            event = {"step": 3, "run_id": scenario.run_id, "kind": "slack", "source": "sim",
                     "value_names": ["tension_N"], "values": [0.0]}
            w.write_message("/tether/events", event, 10**9)
            w.add_metadata(COMMAND_PUBLISHERS_METADATA, runs.record(str, "lyapunov"))


_WORKSPACE: list[Workspace] = []


def use_workspace(root: Path) -> Workspace:
    """Build the workspace in `root` (a test's tmp_path_factory folder) for the targets."""
    _WORKSPACE[:] = [Workspace(root)]
    return _WORKSPACE[0]


def workspace() -> Workspace:
    """The workspace of use_workspace, else one in a temporary folder (removed at exit)."""
    if not _WORKSPACE:
        import atexit

        root = tempfile.mkdtemp(prefix="tethersim-fuzz-")
        atexit.register(shutil.rmtree, root, True)
        use_workspace(Path(root))
    return _WORKSPACE[0]


# -- 1. the scenario loader ---------------------------------------------------------------------

@dataclass(frozen=True)
class ScenarioInput:
    """A real scenario with `edits` (or `text_edits` of its text); `encoding`: written to a
    file in it and loaded from there (load_scenario: read_scenario_text, then the parse);
    `odd_file`: load_scenario of an odd file of the workspace instead."""

    base: str = "retrieval.yaml"
    edits: tuple[Edit, ...] = ()
    text_edits: tuple[TextEdit, ...] = ()
    encoding: str | None = None
    odd_file: str | None = None

    def text(self, ws: Workspace | None = None) -> str:
        path = SCENARIO_DIR / self.base
        text = render(apply_edits(base_doc(path), self.edits), ws) if self.edits else (
            path.read_text())
        return apply_text_edits(text, self.text_edits)


@functools.cache
def scenario_inputs() -> st.SearchStrategy[ScenarioInput]:
    @st.composite
    def build(draw):
        base = draw(st.sampled_from(SCENARIOS))
        kind = draw(st.sampled_from(("edits",) * 7 + ("text", "file", "odd")))
        if kind == "odd":
            return ScenarioInput(base, odd_file=draw(st.sampled_from(Workspace.ODD)))
        if kind == "text":
            return ScenarioInput(base, text_edits=draw(text_edits))
        encoding = draw(st.sampled_from(ENCODINGS)) if kind == "file" else None
        return ScenarioInput(base, draw(edits(SCENARIO_DIR, base, odd_values())),
                             encoding=encoding)

    return build()


@fuzz_target("scenario")
def fuzz_scenario(inp: ScenarioInput) -> None:
    """parse_scenario of the text, or load_scenario of the file (read_scenario_text first)."""
    from tether_base.scenario import load_scenario, parse_scenario
    from tether_base.scenario_yaml import read_scenario_text

    ws = workspace()
    errors = scenario_errors()
    if inp.odd_file is not None:
        path = ws.path(inp.odd_file)
        holds(errors, read_scenario_text, path)
        holds(errors, load_scenario, path, RUN_ID)
        return
    text = inp.text(ws)
    if inp.encoding is None:
        holds(errors, parse_scenario, text, "<fuzz scenario>", RUN_ID)
        return
    path = ws.scratch("scenario.yaml")
    path.write_bytes(text.encode(inp.encoding, errors="replace"))
    holds(errors, load_scenario, path, RUN_ID)


# -- 2. the campaign spec -------------------------------------------------------------------------

@dataclass(frozen=True)
class CampaignInput:
    """A real campaign file with `edits`, parsed as if it were that file (its base scenario
    resolves); `check`: also build the first case (a scenario parse and a 2-step probe run).
    `override`: (scenario path, value) added to its overrides, reaching into the scenario.
    `odd_file`: load_campaign of an odd file of the workspace instead."""

    base: str = "retrieval_montecarlo.yaml"
    edits: tuple[Edit, ...] = ()
    check: bool = False
    override: tuple | None = None
    odd_file: str | None = None

    def text(self, ws: Workspace | None = None) -> str:
        doc = apply_edits(base_doc(CAMPAIGN_DIR / self.base), self.edits)
        if self.override is not None and isinstance(doc, dict):
            overrides = doc.get("overrides")
            doc["overrides"] = {**(overrides if isinstance(overrides, dict) else {}),
                                self.override[0]: self.override[1]}
        return render(doc, ws)


@functools.cache
def _scenario_dotted_paths(name: str) -> tuple[str, ...]:
    """Dotted paths (a.b.0.c) of the base scenario of campaign `name`: override keys."""
    base = (CAMPAIGN_DIR / str(base_doc(CAMPAIGN_DIR / name)["base_scenario"])).resolve()
    return tuple(".".join(map(str, p)) for p in node_paths(base_doc(base)) if p)


@functools.cache
def _campaign_values() -> st.SearchStrategy:
    return st.one_of(odd_values(), st.sampled_from(Workspace.ODD).map(WsPath))


def campaign_inputs() -> st.SearchStrategy[CampaignInput]:
    @st.composite
    def build(draw):
        base = draw(st.sampled_from(CAMPAIGNS))
        kind = draw(st.sampled_from(("edits",) * 6 + ("override",) * 3 + ("odd",)))
        if kind == "odd":
            return CampaignInput(base, odd_file=draw(st.sampled_from(Workspace.ODD)))
        check = draw(st.integers(0, 9)) == 9  # a probe run costs ~10 ms: one in ten (shrinks
        # to no check: 0 is the simplest draw)
        if kind == "override":
            key = draw(st.sampled_from(_scenario_dotted_paths(base)))
            return CampaignInput(base, check=True if draw(st.booleans()) else check,
                                 override=(key, draw(odd_scalars())))
        return CampaignInput(base, draw(edits(CAMPAIGN_DIR, base, _campaign_values())),
                             check=check)

    return build()


@fuzz_target("campaign")
def fuzz_campaign(inp: CampaignInput) -> None:
    """parse_campaign(text, <the real file's path>, check=...), or load_campaign(odd file)."""
    from tether_sim.campaign.spec import load_campaign, parse_campaign

    ws = workspace()
    if inp.odd_file is not None:
        holds(scenario_errors(), load_campaign, ws.path(inp.odd_file), check=False)
        return
    holds(scenario_errors(), parse_campaign, inp.text(ws), str(CAMPAIGN_DIR / inp.base),
          check=inp.check)


# -- 3. the CDR decoder ---------------------------------------------------------------------------

@dataclass(frozen=True)
class ByteEdit:
    """Byte surgery at `at` (modulo the length): 'flip' with mask n, 'u32'/'u64' writes the
    little-endian n there (a length or count field), 'truncate' to `at`, 'insert' `data`,
    'delete' n bytes, 'zero' n bytes (a CRC field becomes 0: no check), 'repeat' n bytes."""

    op: str
    at: int
    n: int = 0
    data: bytes = b""


def apply_byte_edits(data: bytes, ops: tuple[ByteEdit, ...]) -> bytes:
    buf = bytearray(data)
    for e in ops:
        at = e.at % (len(buf) + 1)
        if e.op == "flip" and at < len(buf):
            buf[at] ^= (e.n % 255) + 1
        elif e.op in ("u32", "u64"):
            size = 4 if e.op == "u32" else 8
            buf[at:at + size] = (e.n % (1 << 8 * size)).to_bytes(size, "little")
        elif e.op == "truncate":
            del buf[at:]
        elif e.op == "insert":
            buf[at:at] = e.data
        elif e.op == "delete":
            del buf[at:at + e.n]
        elif e.op == "zero":
            buf[at:at + e.n] = bytes(len(buf[at:at + e.n]))
        elif e.op == "repeat":
            buf[at:at] = buf[at:at + e.n]
    return bytes(buf)


_COUNTS = (0, 1, 2, 3, 4, 7, 8, 255, 2**16, 2**31 - 1, 2**31, 2**32 - 1, 2**32, 2**63,
           2**64 - 1)


def byte_edits(max_at: int, max_edits: int = 4) -> st.SearchStrategy[tuple[ByteEdit, ...]]:
    at = st.integers(0, max_at)
    return st.lists(st.one_of(
        st.builds(ByteEdit, st.just("flip"), at, st.integers(0, 254)),
        st.builds(ByteEdit, st.sampled_from(("u32", "u64")), at,
                  st.one_of(st.sampled_from(_COUNTS), st.integers(0, 2**64 - 1))),
        st.builds(ByteEdit, st.just("truncate"), at),
        st.builds(ByteEdit, st.just("insert"), at, st.just(0), st.binary(min_size=1, max_size=64)),
        st.builds(ByteEdit, st.sampled_from(("delete", "zero", "repeat")), at,
                  st.integers(1, 64)),
    ), min_size=1, max_size=max_edits).map(tuple)


@dataclass(frozen=True)
class CdrInput:
    """`edits` of the real encoding number `base` of the small log's messages (TetherState,
    ActuatorCommand, Clock, ModelDescription), or `data` as is when base is None."""

    base: int | None = None
    edits: tuple[ByteEdit, ...] = ()
    data: bytes = b""

    def bytes(self) -> bytes:
        if self.base is None:
            return self.data
        messages = workspace().raw_messages
        return apply_byte_edits(messages[self.base % len(messages)][2], self.edits)


def cdr_inputs() -> st.SearchStrategy[CdrInput]:
    header = st.sampled_from((b"\x00\x01\x00\x00", b"\x00\x00\x00\x00", b"\x00\x01", b""))
    raw = st.builds(lambda h, body: CdrInput(data=h + body), header, st.binary(max_size=300))
    real = st.builds(CdrInput, st.integers(0, 1 << 10), byte_edits(1 << 10))
    return st.one_of(real, real, real, raw)


@functools.cache
def _decoders() -> tuple[Callable, ...]:
    from tether_msgs_py import cdr
    from tether_msgs_py.topics import CLOCK_TYPE, COMMAND_TYPE, EVENT_TYPE, STATE_TYPE

    out = [cdr.decode_state_inputs, cdr.decode_measurement, cdr.decode_command,
           lambda b: cdr.decode_command(b, with_saturated=True), cdr.decode_event_identity]
    for type_name in (STATE_TYPE, COMMAND_TYPE, EVENT_TYPE, CLOCK_TYPE):
        c = cdr.codec(type_name)
        out.append(c.decoder(c.paths))  # every field
        out.append(c.decoder(c.paths[::-1][:3]))  # a few, the last first
    return tuple(out)


@fuzz_target("cdr")
def fuzz_cdr(inp: CdrInput) -> None:
    """Every decoder the nodes, recorder and replay use, on bytes of any type: a tuple of
    values or CdrError; run_id_of and header_stamp_ns: a value or None, never an error."""
    from tether_msgs_py.cdr import CdrError, header_stamp_ns, run_id_of
    from tether_msgs_py.topics import COMMAND_TYPE, EVENT_TYPE, STATE_TYPE

    data = inp.bytes()
    for decode in _decoders():
        result = holds((CdrError,), decode, data)
        assert result is None or isinstance(result, tuple), result
    for type_name in (STATE_TYPE, COMMAND_TYPE, EVENT_TYPE):
        run_id = holds((), run_id_of, data, type_name)
        assert run_id is None or isinstance(run_id, str), run_id
    stamp = holds((), header_stamp_ns, data)
    assert stamp is None or (isinstance(stamp, int) and stamp >= 0), stamp


# -- 4. the MCAP reader ---------------------------------------------------------------------------

PUBLISHER_JSON = ('["lyapunov"]', '[[0, 3, 0]]', '[[0, 1000000000000, 0]]', '[[0, -5, 0]]',
                  '[[0, 1, 7]]', '[[1e300, 1, 0]]', '[["a", 1, 0]]', '{"a": 1}', "[]", "null",
                  "[[0, 1]]", "NaN", '[[0, "nan", 0]]', "", "[" * 3000, '"x"')


@dataclass(frozen=True)
class McapInput:
    """base 'log' (the writer's zstd log) or 'chunks' (uncompressed, several chunks, an event
    and the command-publishers record) with byte `edits`; or base 'built': a valid MCAP file
    written here, holding `messages` (topic number or None for the message's own topic, real
    message number, CDR edits, log time), `metadata` records and the real schemas with
    `schemas` edits (topic number, text edits: a field dropped, say), so damage the CRCs
    would catch reaches the decoders and RunData; or an odd file of the workspace by name
    (`odd_file`, a FIFO for instance)."""

    base: str = "log"
    edits: tuple[ByteEdit, ...] = ()
    messages: tuple = ()
    metadata: tuple = ()
    odd_file: str | None = None
    schemas: tuple = ()

    def path(self) -> Path:
        """The file to read: the odd file, or the log written to the workspace's scratch."""
        ws = workspace()
        if self.odd_file is not None:
            return ws.path(self.odd_file)
        path = ws.scratch("fuzz.mcap")
        if self.base != "built":
            path.write_bytes(apply_byte_edits(ws.log_bytes[self.base], self.edits))
        else:
            _write_built(path, ws, self)
        return path


def _write_built(path: Path, ws: Workspace, inp: McapInput) -> None:
    from mcap.writer import Writer

    from tether_msgs_py.msg_definitions import build_ros2msg_schema
    from tether_msgs_py.topics import TOPIC_TYPES

    topics = list(TOPIC_TYPES.items()) + [("/odd", "odd_msgs/msg/Nothing")]
    with path.open("wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="fuzz")
        channels = {}
        for i, (topic, type_name) in enumerate(topics):
            text = (build_ros2msg_schema(type_name) if type_name in TOPIC_TYPES.values()
                    else "int32 x\nNoSuchType y\n")
            for j, ops in inp.schemas:
                text = apply_text_edits(text, ops) if j % len(topics) == i else text
            sid = w.register_schema(type_name, "ros2msg", text.encode())
            channels[topic] = w.register_channel(topic, "cdr", sid)
        for topic_index, number, edits_, log_time in inp.messages:
            own, _, data = ws.raw_messages[number % len(ws.raw_messages)]
            topic = own if topic_index is None else topics[topic_index % len(topics)][0]
            w.add_message(channels[topic], log_time, apply_byte_edits(data, edits_), log_time)
        for name, record in inp.metadata:
            w.add_metadata(name, record)
        w.finish()


def mcap_inputs() -> st.SearchStrategy[McapInput]:
    at = 1 << 15
    damaged = st.builds(McapInput, st.sampled_from(("log", "chunks")),
                        byte_edits(at, 3).map(lambda es: tuple(
                            ByteEdit(e.op, e.at - at // 2 if e.at > at // 2 else e.at, e.n,
                                     e.data) for e in es)))  # at < 0: from the end
    message = st.tuples(st.one_of(st.none(), st.integers(0, 16)), st.integers(0, 1 << 10),
                        st.one_of(st.just(()), byte_edits(1 << 9, 2)),
                        st.sampled_from((0, 1, 10**9, 2**63, 2**64 - 1)))
    record = st.one_of(
        st.tuples(st.just("tethersim_command_publishers"), st.fixed_dictionaries(
            {"integrated_node": st.sampled_from(("lyapunov", "", "x")),
             "nodes": st.sampled_from(PUBLISHER_JSON), "runs": st.sampled_from(PUBLISHER_JSON)})),
        st.tuples(st.just("scenario"), st.fixed_dictionaries(
            {"yaml": st.sampled_from(("model: x\n", "", "[", "name: retrieval\n"))})),
        st.tuples(st.text(max_size=8), st.dictionaries(st.text(max_size=4),
                                                       st.text(max_size=4), max_size=2)))
    schema_edits = st.lists(st.builds(TextEdit, st.sampled_from(("dropline", "line")),
                                      st.integers(0, 1 << 12)), min_size=1, max_size=3)
    built = st.builds(McapInput, st.just("built"), st.just(()),
                      st.lists(message, max_size=12).map(tuple),
                      st.lists(record, max_size=3).map(tuple),
                      schemas=st.lists(st.tuples(st.integers(0, 8), schema_edits.map(tuple)),
                                       max_size=2).map(tuple))
    odd = st.builds(McapInput, odd_file=st.sampled_from(Workspace.ODD + ("scenario",)))
    return st.one_of(damaged, damaged, damaged, built, odd)


@fuzz_target("mcap")
def fuzz_mcap(inp: McapInput) -> None:
    """open_log and every query of McapLog, the CDR reads replay and the recorder do on the
    raw messages, and RunData.from_log: a value or LogError."""
    from tether_sim.analysis import RunData
    from tether_sim.logs import LogError, open_log
    from tether_msgs_py.cdr import header_stamp_ns, run_id_of
    from tether_msgs_py.topics import TOPIC_TYPES

    path = inp.path()
    errors = (LogError,)
    log = holds(errors, open_log, path)
    if log is not None:
        topics = holds(errors, log.topics) or {}
        for query in (log.messages, log.sequenced_messages):
            holds(errors, lambda q=query: list(q()))
        for m in holds(errors, lambda: list(log.raw_messages())) or ():
            header_stamp_ns(m.data)
            if m.type_name in TOPIC_TYPES.values():
                run_id_of(m.data, m.type_name)
        for topic in (*list(topics)[:2], "/not/in/the/log"):
            holds(errors, lambda t=topic: list(log.messages(t)))
        holds(errors, log.metadata)
        holds(errors, log.scenario_yaml)
        holds(errors, log.command_publishers)
    holds(errors, RunData.from_log, path)


# -- 5. the command line --------------------------------------------------------------------------

RUNNABLE = ("check", "wiring", "linearize", "analyze", "export")  # main() runs these, cheaply
# run, replay, sweep and the models' studies are parsed only (they start nodes or runs)
COMMAND_WEIGHTS = (("check", 4), ("wiring", 3), ("linearize", 3), ("analyze", 1),
                   ("export", 2), ("run", 3), ("replay", 3), ("sweep", 3), ("poles", 1),
                   ("lqr-study", 1), ("", 1))
IN_FILES = ("scenario", "log", "chunks", "campaign", "mutated") + Workspace.ODD
# outputs only in the workspace: export writes a file beside the output and renames it over
# it, which as root replaced /dev/zero with a regular file (tether_sim/analysis/dataframe.py)
OUT_FILES = ("outdir", "outfile", "newdir")
PATH_DESTS = {"scenario", "log", "campaign"}
OUT_DESTS = {"out", "csv", "parquet", "output_path"}
ARG_NUMBERS = ("nan", "NaN", "inf", "-inf", "Infinity", "-1", "0", "-0", "1", "2", "1e-300",
               "5e-324", "1e308", "1e309", "1e-12", "99999999999999999999999999", "233", "232",
               "101", "0x10", "1_000", "", " ", "abc", "1.5", "10", "0.001", "\u0661\u0662",
               "\uff11", "-5", "4097")
ARG_STRINGS = ("", " ", "-", "--", "-x", "--no-such-option", "lyapunov", "my_node", "a b",
               "/tether/state", "/clock", "tcp://127.0.0.1:1", "tcp://", "::::", "é" * 20,
               "x" * 300, "equilibrium", "local", "dask")


def _finite(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)


# dest: (what it must be, test) -- values that parse must be ones the command can use
# (issue 20, item 5: every argument validated at parse time, exit 2 naming it)
ARG_DOMAINS = {
    "timeout": ("a finite wall time > 0 s", lambda v: _finite(v) and v > 0),
    "rate": ("0 or a finite real-time factor >= 1e-9",
             lambda v: _finite(v) and (v == 0 or v >= 1e-9)),
    "wait_for_subscribers": ("a finite wait >= 0 s", lambda v: _finite(v) and v >= 0),
    "domain_id": ("a ROS domain id from 0 to 232", lambda v: 0 <= v <= 232),
    "workers": ("a worker count >= 1", lambda v: v >= 1),
}


@functools.cache
def _parser():
    from tether_sim.cli import build_parser

    return build_parser()


def _subparsers() -> dict:
    import argparse

    action = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _arg_value(action) -> st.SearchStrategy:
    if action.dest == "scenario":  # a real one of any model (linearize needs some), or odd
        return st.one_of(st.sampled_from(SCENARIOS).map(lambda n: WsPath("real/" + n)),
                         st.sampled_from(IN_FILES).map(WsPath))
    if action.dest in PATH_DESTS:
        return st.sampled_from(IN_FILES).map(WsPath)
    if action.dest in OUT_DESTS:
        return st.sampled_from(OUT_FILES).map(WsPath)
    if action.choices:
        return st.one_of(st.sampled_from(list(action.choices)), st.sampled_from(ARG_STRINGS))
    if action.type in (int, float):
        return st.one_of(st.sampled_from(ARG_NUMBERS), st.floats().map(repr))
    return st.sampled_from(ARG_STRINGS)


@dataclass(frozen=True)
class CliInput:
    """argv of `tethersim` (WsPath items are workspace files; 'mutated' is `scenario`
    written to a file); `sweep_parser`: the same arguments to tether_sim.campaign.cli's
    parser instead (`tethersim sweep` is that parser as a subcommand)."""

    argv: tuple = ()
    scenario: ScenarioInput | None = None
    sweep_parser: bool = False


def cli_inputs() -> st.SearchStrategy[CliInput]:
    names = [name for name, weight in COMMAND_WEIGHTS for _ in range(weight)]

    @st.composite
    def build(draw):
        name = draw(st.sampled_from(names))
        sub = _subparsers().get(name)
        argv: list = [name] if name else []
        actions = [a for a in (sub._actions if sub else ()) if a.dest != "help"]
        argv += [draw(_arg_value(a)) for a in actions if not a.option_strings]
        required = [draw(st.sampled_from(g._group_actions))  # e.g. export's --csv | --parquet
                    for g in (sub._mutually_exclusive_groups if sub else ())
                    if g.required and draw(st.integers(0, 4))]
        for action in required + draw(st.lists(st.sampled_from(
                [a for a in actions if a.option_strings] or [None]), max_size=4)):
            if action is None:
                continue
            argv.append(draw(st.sampled_from(action.option_strings)))
            if action.nargs == 0:
                continue
            low = 0 if action.nargs in ("*", "?") else 1
            count = 1 if action.nargs is None else draw(st.integers(low, 3))
            argv += [draw(_arg_value(action)) for _ in range(count)]
        if draw(st.integers(0, 9)) == 0:  # a stray token somewhere
            argv.insert(draw(st.integers(0, len(argv))),
                        draw(st.sampled_from(ARG_STRINGS + ("-h", "--help"))))
        scenario = draw(scenario_inputs()) if WsPath("mutated") in argv else None
        return CliInput(tuple(argv), scenario, name == "sweep" and draw(st.booleans()))

    return build()


def _check_domains(argv: list, args) -> None:
    import argparse

    sub = _subparsers().get(getattr(args, "command", None))
    for action in (sub._actions if sub else ()):
        value = getattr(args, action.dest, None)
        if value is None or isinstance(value, bool) or action.dest not in vars(args):
            continue
        values = value if isinstance(value, list) else [value]
        what, ok = ARG_DOMAINS.get(action.dest, ("a finite number", _finite))
        if action.dest in ARG_DOMAINS or action.type is float:
            bad = [v for v in values if not ok(v)]
            assert not bad, (f"{'/'.join(action.option_strings) or action.dest} = {bad[0]!r} "
                             f"parsed, but it must be {what}: exit 2 naming it "
                             f"(tethersim {' '.join(map(str, argv))})")
    assert isinstance(args, argparse.Namespace)


def _parse(parser, argv: list):
    """The Namespace, or None for argparse's exit (2; 0 only for -h/--help)."""
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            return parser.parse_args(argv)
        except SystemExit as exc:
            helped = exc.code == 0 and ("-h" in argv or "--help" in argv)
            assert exc.code == 2 or helped, f"argparse exit {exc.code!r} for {argv}"
            return None


def _sweep_parser():
    import argparse

    from tether_sim.campaign.cli import add_parser

    return add_parser(argparse.ArgumentParser(prog="tethersim").add_subparsers())


@fuzz_target("cli")
def fuzz_cli(inp: CliInput) -> None:
    """Parse (exit 2, or values each command can use), then for the cheap commands main():
    an exit code, never 'run failed: <exception>' (the reproduction raises it here)."""
    from tether_sim.cli import main

    ws = workspace()
    if inp.scenario is not None:
        ws.scratch("cli.yaml").write_text(inp.scenario.text(ws))
    files = {"mutated": ws.scratch("cli.yaml")}
    argv = [str(files.get(a) or ws.path(a)) if isinstance(a, WsPath) else a for a in inp.argv]
    if inp.sweep_parser:
        _parse(_sweep_parser(), argv[1:])
        return
    args = _parse(_parser(), argv)
    if args is None:
        return
    _check_domains(argv, args)
    if args.command not in RUNNABLE:
        return
    ws.path("outfile").write_text("an existing file\n")
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        code = main(argv)
    if "run failed:" in err.getvalue():
        _reproduce(argv, err.getvalue())
    assert isinstance(code, int), f"exit code {code!r}"  # the codes' meanings: tethersim -h


def _reproduce(argv: list, said: str) -> None:
    """main() said 'run failed: <exception>': raise that exception with its traceback."""
    from tether_sim.cli import build_parser
    from tether_sim.logs import LogError

    args = build_parser().parse_args(argv)
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            args.func(args)
        except (*scenario_errors(), LogError) as exc:
            raise AssertionError(f"main() said {said!r}; the command raises {exc!r}") from exc
    raise AssertionError(f"main({argv}) said {said.strip()!r}, not reproduced")


# -- the registry ---------------------------------------------------------------------------------

TARGETS: dict[str, tuple[Callable[[], st.SearchStrategy], Callable]] = {
    "scenario": (scenario_inputs, fuzz_scenario),
    "campaign": (campaign_inputs, fuzz_campaign),
    "cdr": (cdr_inputs, fuzz_cdr),
    "mcap": (mcap_inputs, fuzz_mcap),
    "cli": (cli_inputs, fuzz_cli),
}


def warm_up() -> None:
    """What the first example of each kind would pay once (imports, compiled models, the
    first figure), so it does not count against the deadline: every real scenario parsed,
    every real campaign checked, each target on a plain input."""
    from tether_base.scenario import parse_scenario
    from tether_sim.campaign.spec import parse_campaign

    workspace()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name in SCENARIOS:
            parse_scenario((SCENARIO_DIR / name).read_text(), name, RUN_ID)
        for name in CAMPAIGNS:
            parse_campaign((CAMPAIGN_DIR / name).read_text(), str(CAMPAIGN_DIR / name))
    fuzz_cdr(CdrInput(0))
    fuzz_mcap(McapInput("chunks"))
    for argv in (("analyze", WsPath("chunks"), "--out", WsPath("outdir")),
                 ("export", WsPath("log"), "--csv", WsPath("outfile")),
                 ("linearize", SCENARIO_DIR / "platform_transient_lqr.yaml")):
        with contextlib.suppress(AssertionError):  # a defect shows in the fuzzing, not here
            fuzz_cli(CliInput(tuple(str(a) if isinstance(a, Path) else a for a in argv)))
