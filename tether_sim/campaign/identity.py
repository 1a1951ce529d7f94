"""What makes a campaign this campaign: its resolved spec, digested into a fingerprint.

The fingerprint covers everything a row depends on: the base scenario's content, the
overrides, the varied parameters (their values digested), samples, seeds, metrics, the loop,
keep_logs and the optimizer's settings. It leaves out what does not change a row: the name,
the description, the output folder, the executor and the analysis. The output folder keeps
the resolved spec in campaign.json and every row carries the fingerprint, so `--resume` with
another spec is refused, naming what changed, and no table holds two campaigns.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

__all__ = ["FINGERPRINT_COLUMN", "MANIFEST_FILE", "resolved_spec", "fingerprint_of",
           "differences"]

FINGERPRINT_COLUMN = "campaign_fingerprint"
MANIFEST_FILE = "campaign.json"
_SHOWN_VALUES = 5  # values of a varied parameter kept readable in campaign.json


def _digest(value: Any) -> str:
    text = json.dumps(value, sort_keys=True, allow_nan=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _parameter(p) -> dict:
    values = [list(v) if isinstance(v, tuple) else v for v in p.values]
    out = {"paths": list(p.paths), "kind": p.kind}
    if p.kind == "random":
        out.update(distribution=p.distribution, params=dict(sorted(p.dist_params.items())),
                   seed=p.seed)
    else:
        out.update(n_values=len(values), values_sha256=_digest(values),
                   first_values=values[:_SHOWN_VALUES])
    return out


def resolved_spec(spec) -> dict:
    """The row-determining content of a CampaignSpec as plain JSON data (module docstring)."""
    optimize = None
    if spec.optimize is not None:
        o = spec.optimize
        optimize = {"variables": [vars(v) for v in o.variables],
                    "cost": [vars(c) for c in o.cost], "method": o.method,
                    "max_evaluations": o.max_evaluations, "xatol": o.xatol, "fatol": o.fatol,
                    "failed_cost": o.failed_cost}
    data = {"kind": spec.kind,
            "base_scenario_sha256": hashlib.sha256(spec.base_text.encode()).hexdigest(),
            "overrides": dict(sorted(spec.overrides.items())),
            "parameters": [_parameter(p) for p in spec.parameters],
            "samples": spec.samples, "seed": spec.seed, "seed_path": spec.seed_path,
            "metrics": list(spec.metrics), "loop": spec.loop, "keep_logs": spec.keep_logs,
            "optimize": optimize}
    return json.loads(json.dumps(data, default=str))  # as campaign.json will read it back


def fingerprint_of(resolved: dict) -> str:
    return _digest(resolved)


def _short(value: Any, limit: int = 120) -> str:
    text = json.dumps(value, default=str)
    return text if len(text) <= limit else text[:limit] + "..."


def _mapping_changes(label: str, old: dict, new: dict) -> list[str]:
    out = []
    for key in sorted(set(old) | set(new)):
        if key not in old:
            out.append(f"{label}.{key} added ({_short(new[key])})")
        elif key not in new:
            out.append(f"{label}.{key} removed (was {_short(old[key])})")
        elif old[key] != new[key]:
            out.append(f"{label}.{key}: {_short(old[key])} -> {_short(new[key])}")
    return out


def _parameter_changes(old: list, new: list) -> list[str]:
    out = []
    for i in range(max(len(old), len(new))):
        a = old[i] if i < len(old) else None
        b = new[i] if i < len(new) else None
        if a == b:
            continue
        if a is None or b is None:
            p = a or b
            out.append(f"parameters[{i}] ({', '.join(p['paths'])}) "
                       f"{'added' if a is None else 'removed'}")
            continue
        where = f"parameters[{i}] ({', '.join(b['paths'])})"
        if a.get("n_values") != b.get("n_values"):
            out.append(f"{where}: {a.get('n_values')} values -> {b.get('n_values')} values")
        else:
            out.extend(_mapping_changes(where, a, b))
    return out


def differences(old: dict, new: dict) -> list[str]:
    """What changed from the resolved spec `old` (campaign.json) to `new`, one phrase each."""
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if a == b:
            continue
        if key == "base_scenario_sha256":
            out.append(f"the base scenario's content (sha256 {str(a)[:12]}... -> "
                       f"{str(b)[:12]}...)")
        elif key == "overrides" and isinstance(a, dict) and isinstance(b, dict):
            out.extend(_mapping_changes("overrides", a, b))
        elif key == "parameters" and isinstance(a, list) and isinstance(b, list):
            out.extend(_parameter_changes(a, b))
        else:
            out.append(f"{key}: {_short(a)} -> {_short(b)}")
    return out
