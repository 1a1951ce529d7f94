"""Campaign files: parse and validate everything before a single run starts.

Unknown keys are errors; docs/campaigns.md ("The campaign file") describes every field.
Parameter paths are checked against the scenario itself: the first case is built with every
value applied (parse_scenario), so a path the scenario does not know fails here, naming it.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tether_base.errors import ParameterError, ScenarioError
from tether_base.scenario_yaml import dump_yaml, load_yaml, read_scenario_text, top_level

__all__ = ["CampaignSpec", "Parameter", "ExecutorSpec", "OptimizeSpec", "CostTerm", "Variable",
           "load_campaign", "parse_campaign", "set_path", "DISTRIBUTIONS"]

_TOP_KEYS = {"name", "description", "kind", "base_scenario", "overrides", "parameters", "samples",
             "seed", "seed_path", "metrics", "output", "keep_logs", "loop", "executor", "analysis",
             "optimize"}
_PARAM_KEYS = {"path", "paths", "kind", "values", "start", "stop", "num", "distribution", "params",
               "seed"}
# distribution -> its parameters (numpy.random.Generator conventions)
DISTRIBUTIONS = {"normal": ("mean", "std"), "uniform": ("low", "high"),
                 "lognormal": ("mean", "sigma")}  # lognormal: mean, sigma of the log
# Bounds on the work a file may ask for, checked before a case is expanded (measured: 100,000
# cases of five random parameters take 27 s and 59 MB to draw; --max-cases raises the first)
MAX_CASES = 200_000
MAX_GRID_POINTS = 1_000_000
MAX_CAMPAIGN_BYTES = 1_000_000
_LOG_FLOAT_MAX = math.log(1.7976931348623157e308)  # 709.78: exp() of more overflows


def _where(path: str | None) -> str:
    return path or "<campaign>"


@dataclass(frozen=True)
class Parameter:
    """One varied input: a grid, a list (several paths may vary together) or a distribution."""

    paths: tuple[str, ...]
    kind: str  # grid | list | random
    values: tuple = ()  # grid/list: one entry per point (a tuple of len(paths) for several)
    distribution: str = ""
    dist_params: dict = field(default_factory=dict)
    seed: int | None = None

    @property
    def column(self) -> str:
        return self.paths[0]


@dataclass(frozen=True)
class ExecutorSpec:
    kind: str = "local"  # local | dask
    workers: int | None = None  # None: every core (local) / the cluster's workers
    address: str | None = None  # dask: a running scheduler (tcp://host:8786)
    chunk_size: int | None = None  # cases per task; None: chosen from the case count


@dataclass(frozen=True)
class Variable:
    path: str
    initial: float
    lower: float | None = None
    upper: float | None = None


@dataclass(frozen=True)
class CostTerm:
    metric: str
    weight: float = 1.0
    target: float = 0.0
    power: int = 1  # 1: weight * (metric - target); 2: weight * (metric - target)^2


@dataclass(frozen=True)
class OptimizeSpec:
    variables: tuple[Variable, ...]
    cost: tuple[CostTerm, ...]
    method: str = "Nelder-Mead"
    max_evaluations: int = 200
    xatol: float = 1e-4
    fatol: float = 1e-6
    failed_cost: float = 1e12  # the cost of a case that fails: the simplex moves away from it


@dataclass(frozen=True)
class CampaignSpec:
    name: str
    description: str
    kind: str
    path: str | None
    base_scenario_path: str
    base_text: str
    base_data: dict
    overrides: dict
    parameters: tuple[Parameter, ...]
    samples: int | None
    seed: int
    seed_path: str | None
    metrics: tuple[str, ...]
    output: Path
    keep_logs: bool
    loop: str
    executor: ExecutorSpec
    analysis: dict
    optimize: OptimizeSpec | None
    source_text: str = ""

    @property
    def base_hash(self) -> str:
        """Digest of what every case starts from: a changed base scenario or override makes
        new case ids, so --resume never mixes two campaigns' results."""
        h = hashlib.sha256(self.base_text.encode())
        h.update(repr(sorted(self.overrides.items())).encode())
        return h.hexdigest()[:16]

    @functools.cached_property
    def resolved(self) -> dict:
        """What every row depends on, as plain data (tether_sim.campaign.identity)."""
        from tether_sim.campaign.identity import resolved_spec

        return resolved_spec(self)

    @functools.cached_property
    def fingerprint(self) -> str:
        """The digest of `resolved`: campaign.json and every row carry it."""
        from tether_sim.campaign.identity import fingerprint_of

        return fingerprint_of(self.resolved)

    @property
    def input_columns(self) -> tuple[str, ...]:
        cols = []
        for p in self.parameters:
            cols.extend(p.paths)
        if self.optimize is not None:
            cols.extend(v.path for v in self.optimize.variables)
        return tuple(dict.fromkeys(cols))


# ---- dotted paths ---------------------------------------------------------------------------
_PATH_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.([A-Za-z_][A-Za-z0-9_]*|[0-9]+))*")
_SECTIONS = ("model", "initial_state", "controller", "run", "measurement", "impulses", "record")


def _check_path(path: Any, where: str) -> str:
    if not isinstance(path, str) or not _PATH_RE.fullmatch(path):
        raise ScenarioError(f"{where} = {path!r}: must be a dotted path into the scenario "
                            "(e.g. model.params.subsatellite_mass_kg, initial_state.theta_deg)")
    if path.split(".")[0] not in _SECTIONS:
        raise ScenarioError(f"{where} = {path!r}: must start with one of {list(_SECTIONS)}")
    return path


def set_path(data: dict, path: str, value: Any) -> None:
    """Set `path` in the nested mapping, creating missing mappings (the scenario parser then
    refuses a key its section does not know, naming it)."""
    node = data
    keys = path.split(".")
    for i, key in enumerate(keys[:-1]):
        nxt = keys[i + 1]
        if isinstance(node, list):
            if not key.isdigit():
                raise ScenarioError(f"{path}: {'.'.join(keys[:i])} is a list: {key!r} is not an "
                                    "index")
            idx = int(key)
            if not 0 <= idx < len(node):
                raise ScenarioError(f"{path}: index {idx} outside the list of {len(node)} entries")
            node = node[idx]
            continue
        if not isinstance(node, dict):
            raise ScenarioError(f"{path}: {'.'.join(keys[:i])} is not a mapping")
        if node.get(key) is None:
            node[key] = [] if nxt.isdigit() else {}
        node = node[key]
    last = keys[-1]
    if isinstance(node, list):
        if not last.isdigit():
            raise ScenarioError(f"{path}: {'.'.join(keys[:-1])} is a list: {last!r} is not an "
                                "index")
        idx = int(last)
        if not 0 <= idx < len(node):
            raise ScenarioError(f"{path}: index {idx} outside the list of {len(node)} entries")
        node[idx] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise ScenarioError(f"{path}: {'.'.join(keys[:-1])} is not a mapping")


# ---- field parsers ---------------------------------------------------------------------------
def _finite(value: int | float) -> bool:
    """A number a float holds: a Python int beyond 1.8e308 overflows float()."""
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not _finite(value):
        raise ScenarioError(f"{where} = {value!r}: must be a finite number")
    return float(value)


def _integer(value: Any, where: str, minimum: int, maximum: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(f"{where} = {value!r}: must be an integer ({what})")
    if not minimum <= value <= maximum:
        raise ScenarioError(f"{where} = {value!r}: must be {minimum} to {maximum:,} ({what})")
    return value


def _mapping(value: Any, where: str) -> dict:
    """A mapping whose keys are text (a key 5 or null is named, not a TypeError later)."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ScenarioError(f"{where} must be a mapping, got {type(value).__name__}")
    bad = [k for k in value if not isinstance(k, str)]
    if bad:
        raise ScenarioError(f"{where}: key {bad[0]!r} is not text (a field name)")
    return value


def _name(value: Any, where: str, options) -> str:
    """One of `options`, named; a list or a mapping in its place is refused, not hashed."""
    if not isinstance(value, str) or value not in options:
        raise ScenarioError(f"{where} = {value!r}: must be one of {sorted(options)}")
    return value


def _scalar_value(value: Any, where: str) -> Any:
    """A value a scenario field can take: a number, a string, a bool, or a list/mapping of them."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        if not _finite(value):
            raise ScenarioError(f"{where} = {value!r}: must be finite (a float holds it)")
        return value
    if isinstance(value, (list, dict)):
        return value
    raise ScenarioError(f"{where} = {value!r}: not a YAML scalar, list or mapping")


def _parse_parameter(raw: Any, i: int) -> Parameter:
    where = f"parameters[{i}]"
    raw = _mapping(raw, where)
    unknown = sorted(set(raw) - _PARAM_KEYS)
    if unknown:
        raise ScenarioError(f"{where}: unknown field(s) {unknown}; known: {sorted(_PARAM_KEYS)}")
    paths = _parameter_paths(raw, where)
    kind = _name(raw.get("kind"), f"{where}.kind", ("grid", "list", "random"))
    allowed = {"grid": {"values", "start", "stop", "num"}, "list": {"values"},
               "random": {"distribution", "params", "seed"}}[kind] | {"path", "paths", "kind"}
    extra = sorted(set(raw) - allowed)
    if extra:
        raise ScenarioError(f"{where}: field(s) {extra} do not belong to kind {kind}")
    if len(paths) > 1 and kind != "list":
        raise ScenarioError(f"{where}: several paths vary together only with kind: list")
    if kind == "random":
        return _random_parameter(raw, where, paths)
    if kind == "grid" and "values" in raw and ({"start", "stop", "num"} & set(raw)):
        raise ScenarioError(f"{where}: give values or start/stop/num, not both")
    if "values" in raw:
        return _listed_parameter(raw, where, paths, kind)
    if kind == "list":
        raise ScenarioError(f"{where}: kind list needs values")
    return _grid_range_parameter(raw, where, paths)


def _parameter_paths(raw: dict, where: str) -> tuple[str, ...]:
    """The dotted path (`path`) or paths varied together (`paths`) of one parameter."""
    if ("path" in raw) == ("paths" in raw):
        raise ScenarioError(f"{where}: give path (one input) or paths (inputs varied together)")
    if "path" in raw:
        return (_check_path(raw["path"], f"{where}.path"),)
    if not isinstance(raw["paths"], list) or not raw["paths"]:
        raise ScenarioError(f"{where}.paths must be a non-empty list of dotted paths")
    paths = tuple(_check_path(p, f"{where}.paths[{j}]") for j, p in enumerate(raw["paths"]))
    if len(set(paths)) != len(paths):
        raise ScenarioError(f"{where}.paths: a path is named twice")
    return paths


def _random_parameter(raw: dict, where: str, paths: tuple[str, ...]) -> Parameter:
    """kind: random, its distribution, the distribution's parameters and its own seed."""
    dist = _name(raw.get("distribution"), f"{where}.distribution", DISTRIBUTIONS)
    params = _mapping(raw.get("params"), f"{where}.params")
    need = DISTRIBUTIONS[dist]
    if sorted(params) != sorted(need):
        raise ScenarioError(f"{where}.params = {params!r}: distribution {dist} takes "
                            f"exactly {list(need)}")
    values = {k: _number(v, f"{where}.params.{k}") for k, v in params.items()}
    spread = values.get("std", values.get("sigma"))
    if spread is not None and spread < 0:
        raise ScenarioError(f"{where}.params: the spread must be >= 0, got {spread}")
    if dist == "lognormal" and values["mean"] + 8 * values["sigma"] > _LOG_FLOAT_MAX:
        raise ScenarioError(f"{where}.params: lognormal mean = {values['mean']:g}, sigma = "
                            f"{values['sigma']:g} (of the log): exp(mean + 8 sigma) must stay "
                            f"below the largest float, so mean + 8 sigma <= {_LOG_FLOAT_MAX:.2f}")
    if dist == "uniform" and not math.isfinite(values["high"] - values["low"]):
        raise ScenarioError(f"{where}.params: high - low overflows a float: a narrower range")
    if dist == "uniform" and not values["low"] < values["high"]:
        raise ScenarioError(f"{where}.params: low = {values['low']} must be below "
                            f"high = {values['high']} (an empty range)")
    seed = raw.get("seed")
    if seed is not None:
        seed = _integer(seed, f"{where}.seed", 0, 2**63 - 1, "the draws' seed")
    return Parameter(paths, "random", (), dist, values, seed)


def _listed_parameter(raw: dict, where: str, paths: tuple[str, ...], kind: str) -> Parameter:
    """kind: list, or kind: grid with its values listed."""
    values = raw["values"]
    if not isinstance(values, list) or not values:
        raise ScenarioError(f"{where}.values must be a non-empty list (an empty range "
                            "runs nothing)")
    out = []
    for j, v in enumerate(values):
        if kind == "grid":
            out.append(_number(v, f"{where}.values[{j}]"))
        elif len(paths) > 1:
            if not isinstance(v, list) or len(v) != len(paths):
                raise ScenarioError(f"{where}.values[{j}] = {v!r}: must be a list of "
                                    f"{len(paths)} values, one per path")
            out.append(tuple(_scalar_value(x, f"{where}.values[{j}][{m}]")
                             for m, x in enumerate(v)))
        else:
            out.append(_scalar_value(v, f"{where}.values[{j}]"))
    return Parameter(paths, kind, tuple(out))


def _grid_range_parameter(raw: dict, where: str, paths: tuple[str, ...]) -> Parameter:
    """kind: grid from start, stop and num (evenly spaced, both ends included)."""
    missing = sorted({"start", "stop", "num"} - set(raw))
    if missing:
        raise ScenarioError(f"{where}: kind grid needs values or start, stop and num "
                            f"(missing {missing})")
    start = _number(raw["start"], f"{where}.start")
    stop = _number(raw["stop"], f"{where}.stop")
    num = raw["num"]
    if isinstance(num, bool) or not isinstance(num, int) or num < 1:
        raise ScenarioError(f"{where}.num = {num!r}: must be an integer >= 1 (an empty range "
                            "runs nothing)")
    if num > MAX_GRID_POINTS:
        raise ScenarioError(f"{where}.num = {num}: at most {MAX_GRID_POINTS:,} points")
    if num > 1 and start == stop:
        raise ScenarioError(f"{where}: start = stop = {start} with num = {num}: an empty range "
                            "(give num: 1 for a single value)")
    import numpy as np

    with np.errstate(over="ignore", invalid="ignore"):
        values = np.linspace(start, stop, num)
    if not np.all(np.isfinite(values)):
        raise ScenarioError(f"{where}: start = {start:g} to stop = {stop:g} spans more than a "
                            "float holds (stop - start overflows): give a narrower range")
    return Parameter(paths, "grid", tuple(float(v) for v in values))


def _parse_executor(raw: Any) -> ExecutorSpec:
    raw = _mapping(raw, "executor")
    unknown = sorted(set(raw) - {"kind", "workers", "address", "chunk_size"})
    if unknown:
        raise ScenarioError(f"executor: unknown field(s) {unknown}; known: "
                            "['address', 'chunk_size', 'kind', 'workers']")
    kind = raw.get("kind", "local")
    if kind not in ("local", "dask"):
        raise ScenarioError(f"executor.kind = {kind!r}: must be local or dask")
    workers = raw.get("workers")
    if workers is not None:
        workers = _integer(workers, "executor.workers", 1, 4096, "worker processes")
    address = raw.get("address")
    if address is not None:
        from tether_sim.cli_args import SCHEDULER_ADDRESS

        if kind != "dask" or not isinstance(address, str) or not SCHEDULER_ADDRESS.fullmatch(
                address):
            raise ScenarioError(f"executor.address = {address!r}: a scheduler address "
                                "(scheme://host:port, e.g. tcp://127.0.0.1:8786), with kind: dask")
    chunk = raw.get("chunk_size")
    if chunk is not None:
        chunk = _integer(chunk, "executor.chunk_size", 1, 100_000, "cases per task")
    return ExecutorSpec(kind, workers, address, chunk)


def _parse_optimize(raw: Any) -> OptimizeSpec:
    raw = _mapping(raw, "optimize")
    known = {"variables", "cost", "method", "max_evaluations", "xatol", "fatol", "failed_cost"}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise ScenarioError(f"optimize: unknown field(s) {unknown}; known: {sorted(known)}")
    variables = raw.get("variables")
    if not isinstance(variables, list) or not variables:
        raise ScenarioError("optimize.variables must be a non-empty list of "
                            "{path, initial, lower, upper}")
    out_vars = []
    for i, v in enumerate(variables):
        where = f"optimize.variables[{i}]"
        v = _mapping(v, where)
        unknown = sorted(set(v) - {"path", "initial", "lower", "upper"})
        if unknown:
            raise ScenarioError(f"{where}: unknown field(s) {unknown}")
        if "initial" not in v:
            raise ScenarioError(f"{where}.initial is required (the simplex starts there)")
        lower = None if v.get("lower") is None else _number(v["lower"], f"{where}.lower")
        upper = None if v.get("upper") is None else _number(v["upper"], f"{where}.upper")
        initial = _number(v["initial"], f"{where}.initial")
        if lower is not None and upper is not None and not lower < upper:
            raise ScenarioError(f"{where}: lower = {lower} must be below upper = {upper}")
        if (lower is not None and initial < lower) or (upper is not None and initial > upper):
            raise ScenarioError(f"{where}.initial = {initial} is outside [lower, upper]")
        out_vars.append(Variable(_check_path(v.get("path"), f"{where}.path"),
                                 initial, lower, upper))
    if len({v.path for v in out_vars}) != len(out_vars):
        raise ScenarioError("optimize.variables: a path is named twice")
    cost = raw.get("cost")
    if not isinstance(cost, list) or not cost:
        raise ScenarioError(
            "optimize.cost must be a non-empty list of {metric, weight, target, power}")
    terms = []
    for i, c in enumerate(cost):
        where = f"optimize.cost[{i}]"
        c = _mapping(c, where)
        unknown = sorted(set(c) - {"metric", "weight", "target", "power"})
        if unknown:
            raise ScenarioError(f"{where}: unknown field(s) {unknown}")
        if not isinstance(c.get("metric"), str):
            raise ScenarioError(f"{where}.metric is required (a metric name)")
        power = c.get("power", 1)
        if power not in (1, 2):
            raise ScenarioError(f"{where}.power = {power!r}: must be 1 or 2")
        terms.append(CostTerm(c["metric"], _number(c.get("weight", 1.0), f"{where}.weight"),
                              _number(c.get("target", 0.0), f"{where}.target"), power))
    method = raw.get("method", "Nelder-Mead")
    if method != "Nelder-Mead":
        raise ScenarioError(f"optimize.method = {method!r}: only Nelder-Mead (Abel's fminsearch)")
    return OptimizeSpec(
        tuple(out_vars), tuple(terms), method,
        _integer(raw.get("max_evaluations", 200), "optimize.max_evaluations", 1, 100_000,
                 "runs"),
        _number(raw.get("xatol", 1e-4), "optimize.xatol"),
        _number(raw.get("fatol", 1e-6), "optimize.fatol"),
        _number(raw.get("failed_cost", 1e12), "optimize.failed_cost"))


def _resolve(base: Path | None, value: Any, where: str) -> Path:
    if not isinstance(value, str) or not value:
        raise ScenarioError(f"{where} = {value!r}: must be a path")
    try:
        p = Path(value).expanduser()
        if not p.is_absolute() and base is not None:
            p = base / p
        return p.resolve()
    except (ValueError, UnicodeError, OSError) as exc:  # a NUL, a lone surrogate, a loop
        raise ScenarioError(f"{where} = {value!r}: not a usable path ({exc})") from None


def parse_campaign(text: str, path: str | None = None, *, check: bool = True,
                   max_cases: int = MAX_CASES) -> CampaignSpec:
    """Validate a campaign's YAML text; ScenarioError names the offending field.

    check: also build the first case's scenario (every path applied) and probe the metric
    names, so nothing runs with a bad file (the CLI always checks).
    max_cases: the most cases the campaign may have (counted before any is expanded)."""
    where = _where(path)
    raw = load_yaml(text, where)
    name, kind = _parse_header(raw, where)
    here = Path(path).resolve().parent if path else None
    base_path, base_text, base_data = _load_base_scenario(raw, here)
    overrides = _mapping(raw.get("overrides"), "overrides")
    for key, value in overrides.items():
        _check_path(key, f"overrides key {key!r}")
        _scalar_value(value, f"overrides.{key}")
    parameters, varied = _parse_parameters(raw, overrides)
    samples = _parse_samples(raw, parameters)
    _check_case_count(parameters, samples, max_cases)
    seed = _integer(raw.get("seed", 0), "seed", 0, 2**63 - 1, "the campaign seed")
    seed_path = raw.get("seed_path")
    if seed_path is not None:
        seed_path = _check_path(seed_path, "seed_path")
        if seed_path in varied or seed_path in overrides:
            raise ScenarioError(f"seed_path = {seed_path}: is also varied or overridden")
    metrics = _parse_metrics(raw)
    output, keep_logs, loop = _parse_output(raw, here)
    optimize = _parse_optimize_section(raw, kind, parameters, overrides)
    spec = CampaignSpec(
        name=name, description=str(raw.get("description") or ""), kind=kind, path=path,
        base_scenario_path=str(base_path), base_text=base_text, base_data=base_data,
        overrides=dict(overrides), parameters=parameters, samples=samples, seed=seed,
        seed_path=seed_path, metrics=tuple(metrics), output=output, keep_logs=keep_logs,
        loop=loop, executor=_parse_executor(raw.get("executor")),
        analysis=_mapping(raw.get("analysis"), "analysis"), optimize=optimize, source_text=text)
    if spec.optimize is not None:
        missing = [t.metric for t in spec.optimize.cost if t.metric not in spec.metrics]
        if missing:
            raise ScenarioError(f"optimize.cost names metric(s) {missing} that are not in metrics")
    from tether_sim.campaign.analyses import check_analysis

    check_analysis(spec)
    check_physical_bounds(spec)
    if check:
        check_campaign(spec)
    return spec


def _parse_header(raw: Any, where: str) -> tuple[str, str]:
    """The top level is a mapping of known fields; the campaign's name and kind."""
    name = top_level(raw, where, "campaign", _TOP_KEYS)
    kind = raw.get("kind", "sweep")
    if kind not in ("sweep", "optimize"):
        raise ScenarioError(f"kind = {kind!r}: must be sweep or optimize")
    return name, kind


def _load_base_scenario(raw: dict, here: Path | None) -> tuple[Path, str, dict]:
    """The base scenario's path (relative to the campaign file), text and mapping."""
    if "base_scenario" not in raw:
        raise ScenarioError("base_scenario is required (the scenario file every case starts from)")
    base_path = _resolve(here, raw["base_scenario"], "base_scenario")
    try:
        base_text = read_scenario_text(base_path)
    except (OSError, ScenarioError) as exc:
        raise ScenarioError(f"base_scenario = {raw['base_scenario']!r}: {exc}") from None
    base_data = load_yaml(base_text, str(base_path))
    if not isinstance(base_data, dict):
        raise ScenarioError(f"base_scenario {base_path}: not a scenario mapping")
    return base_path, base_text, base_data


def _parse_parameters(raw: dict, overrides: dict) -> tuple[tuple[Parameter, ...], set[str]]:
    """The parameters and the set of paths they vary (each at most once, none overridden)."""
    params_raw = raw.get("parameters") or []
    if not isinstance(params_raw, list):
        raise ScenarioError("parameters must be a list")
    parameters = tuple(_parse_parameter(p, i) for i, p in enumerate(params_raw))
    seen: set[str] = set()
    for p in parameters:
        for q in p.paths:
            if q in seen:
                raise ScenarioError(f"parameters: {q} is varied twice")
            if q in overrides:
                raise ScenarioError(f"parameters: {q} is also in overrides (one or the other)")
            seen.add(q)
    return parameters, seen


def _parse_samples(raw: dict, parameters: tuple[Parameter, ...]) -> int | None:
    """The Monte Carlo draw count: required with a random parameter, refused without one."""
    has_random = any(p.kind == "random" for p in parameters)
    samples = raw.get("samples")
    if samples is not None:
        if isinstance(samples, bool) or not isinstance(samples, int):
            raise ScenarioError(f"samples = {samples!r}: must be an integer (Monte Carlo draws)")
        if samples < 0:
            raise ScenarioError(f"samples = {samples}: must be >= 1 (a negative sample count)")
        if samples == 0:
            raise ScenarioError("samples = 0: must be >= 1 (no draw runs nothing)")
        if not has_random:
            raise ScenarioError("samples is given but no parameter is kind: random")
    elif has_random:
        raise ScenarioError("samples is required when a parameter is kind: random")
    return samples


def _check_case_count(parameters: tuple[Parameter, ...], samples: int | None,
                      max_cases: int) -> None:
    """The case count (grid and list points times samples) against max_cases, before the
    cases are expanded: a file must not make the driver draw for minutes or exhaust memory."""
    n = samples or 1
    for p in parameters:
        if p.kind != "random":
            n *= len(p.values)
    if n > max_cases:
        points = " x ".join([str(len(p.values)) for p in parameters if p.kind != "random"]
                            + ([f"{samples:,} samples"] if samples else []))
        raise ScenarioError(f"the campaign has {n:,} cases ({points}), more than the limit of "
                            f"{max_cases:,}: fewer points or samples, or raise the limit with "
                            "--max-cases N (the driver holds every case: about 0.6 kB each)")


def _parse_metrics(raw: dict) -> list[str]:
    metrics = raw.get("metrics")
    if not isinstance(metrics, list) or not metrics or not all(isinstance(m, str) for m in metrics):
        raise ScenarioError("metrics must be a non-empty list of metric names "
                            "(tether_sim/analysis/metrics.py, docs/campaigns.md)")
    if len(set(metrics)) != len(metrics):
        raise ScenarioError("metrics: a metric is named twice")
    return metrics


def _parse_output(raw: dict, here: Path | None) -> tuple[Path, bool, str]:
    """Where the results go, whether each run's log is kept, and which loop runs the cases."""
    if "output" not in raw:
        raise ScenarioError("output is required (the directory of the results table)")
    output = _resolve(here, raw["output"], "output")
    if output.exists() and not output.is_dir():
        raise ScenarioError(f"output = {raw['output']!r}: {output} is a file, not a directory")
    keep_logs = raw.get("keep_logs", False)
    if not isinstance(keep_logs, bool):
        raise ScenarioError(f"keep_logs = {keep_logs!r}: must be true or false")
    loop = raw.get("loop", "auto")
    if loop not in ("auto", "compiled", "python"):
        raise ScenarioError(f"loop = {loop!r}: must be auto, compiled or python")
    if keep_logs and loop == "compiled":
        raise ScenarioError("keep_logs: true needs the Python loop (loop: auto or python): the "
                            "compiled loop keeps no messages to log")
    return output, keep_logs, loop


def _parse_optimize_section(raw: dict, kind: str, parameters: tuple[Parameter, ...],
                            overrides: dict) -> OptimizeSpec | None:
    """The optimize section: present exactly when kind is optimize, which varies no parameters."""
    if kind == "optimize":
        if "optimize" not in raw:
            raise ScenarioError("kind: optimize needs an optimize section")
        optimize = _parse_optimize(raw["optimize"])
        if parameters:
            raise ScenarioError("kind: optimize varies optimize.variables, not parameters")
        for v in optimize.variables:
            if v.path in overrides:
                raise ScenarioError(f"optimize.variables: {v.path} is also in overrides")
        return optimize
    if "optimize" in raw:
        raise ScenarioError("optimize is given but kind is not optimize")
    return None


def _values_to_check(p: Parameter) -> list[tuple[str, Any]]:
    """(path, value) pairs that bound every value a parameter takes: a grid's ends (its
    points lie between), each listed value, a uniform's ends, a normal's mean."""
    if p.kind == "random":
        d = p.dist_params
        ends = {"uniform": (d.get("low"), d.get("high")), "normal": (d.get("mean"),)}
        return [(p.paths[0], v) for v in ends.get(p.distribution, ())]
    if p.kind == "grid":
        return [(p.paths[0], p.values[0]), (p.paths[0], p.values[-1])]
    pairs = []
    for v in p.values:
        pairs.extend(zip(p.paths, v if len(p.paths) > 1 else (v,)))
    return pairs


def check_physical_bounds(spec: CampaignSpec) -> None:
    """Every override and varied value inside its model's physical bound (tether_base.bounds,
    docs/scenario_keys.md), before a case runs: the error names the path, the value and the
    bound. Random draws beyond a bound (a normal's tail) fail their own case, named."""
    from tether_base.path_bounds import check_path_value

    model = (spec.overrides.get("model.name")
             or (spec.base_data.get("model") or {}).get("name"))
    pairs = list(spec.overrides.items())
    for p in spec.parameters:
        pairs.extend(_values_to_check(p))
    for path, value in pairs:
        try:
            check_path_value(model, path, value)
        except (ScenarioError, ParameterError) as exc:
            raise ScenarioError(f"{_where(spec.path)}: {exc}") from None


def first_case_values(spec: CampaignSpec) -> dict[str, Any]:
    """The values of case 0 (random parameters at their distribution's centre)."""
    values: dict[str, Any] = {}
    for p in spec.parameters:
        if p.kind == "random":
            d = p.dist_params
            centre = {"normal": d.get("mean"),
                      "uniform": 0.5 * (d.get("low", 0) + d.get("high", 0)),
                      "lognormal": math.exp(d.get("mean", 0.0))}[p.distribution]
            values[p.paths[0]] = centre
        else:
            first = p.values[0]
            for q, v in zip(p.paths, first if len(p.paths) > 1 else (first,)):
                values[q] = v
    if spec.optimize is not None:
        values.update({v.path: v.initial for v in spec.optimize.variables})
    return values


def scenario_data(spec: CampaignSpec, values: dict[str, Any], seed: int | None = None) -> dict:
    """The base scenario mapping with the overrides, the case's values and its seed applied."""
    data = copy.deepcopy(spec.base_data)
    for key, value in spec.overrides.items():
        set_path(data, key, value)
    for key, value in values.items():
        set_path(data, key, value)
    if spec.seed_path is not None and seed is not None:
        set_path(data, spec.seed_path, int(seed))
    return data


def check_campaign(spec: CampaignSpec) -> None:
    """Build the first case with every value applied (a path the scenario does not know, or a
    value it refuses, fails here) and check the metric names against a short run's."""
    from tether_base.scenario import parse_scenario
    from tether_sim.campaign.metrics import check_metric_names

    values = first_case_values(spec)
    text = dump_yaml(scenario_data(spec, values, 0 if spec.seed_path else None))
    try:
        scenario = parse_scenario(text, spec.base_scenario_path)
    except (ScenarioError, ParameterError) as exc:
        varied = ", ".join(values) or "(none)"
        raise ScenarioError(f"{_where(spec.path)}: the base scenario with the campaign's values "
                            f"applied ({varied}) is not a valid scenario: {exc}") from None
    from tether_base.errors import SimulationError

    try:
        check_metric_names(spec, scenario)  # a two-step probe run of the first case
    except SimulationError as exc:
        raise ScenarioError(f"{_where(spec.path)}: the first case does not run two steps "
                            f"({exc})") from None


def load_campaign(path: str | Path, *, check: bool = True,
                  max_cases: int = MAX_CASES) -> CampaignSpec:
    """A campaign file (a regular file of at most MAX_CAMPAIGN_BYTES, UTF-8) parsed."""
    from tether_base.guarded_files import read_guarded_text

    text = read_guarded_text(path, "campaign", MAX_CAMPAIGN_BYTES)
    return parse_campaign(text, str(path), check=check, max_cases=max_cases)
