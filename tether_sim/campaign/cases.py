"""A campaign expanded into its cases: a deterministic list, the same for every executor.

Case i has
  values   one value per varied path: grid/list points in Cartesian order (the first
           parameter varies slowest), then the random draws of sample s = i mod samples;
  seed     derived from the campaign seed and i (numpy SeedSequence), handed to the scenario's
           seed_path (e.g. measurement.seed) when the campaign names one;
  case_id  a digest of the base scenario (with overrides), the values and the seed: a rerun
           with --resume skips exactly the cases whose inputs are unchanged.
Random draws: parameter j draws from PCG64(SeedSequence([seed_j, s])), seed_j its own `seed` or
one derived from the campaign seed and its path, so adding a parameter never changes another's
draws,
and a case's values never depend on which process runs it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from tether_sim.campaign.spec import CampaignSpec, Parameter

__all__ = ["Case", "expand_cases", "case_id", "case_seed", "count_cases"]


@dataclass(frozen=True)
class Case:
    index: int
    case_id: str
    values: dict[str, Any]
    seed: int


def _plain(value: Any) -> Any:
    """numpy scalars as Python ones (YAML, JSON and Parquet take these)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def case_seed(campaign_seed: int, index: int) -> int:
    return int(np.random.SeedSequence([campaign_seed, index]).generate_state(1, np.uint64)[0]
               >> np.uint64(1))  # < 2**63: a scenario's seed field takes it


def case_id(base_hash: str, values: dict[str, Any], seed: int) -> str:
    text = json.dumps({"base": base_hash, "values": values, "seed": seed}, sort_keys=True,
                      allow_nan=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _param_seed(spec: CampaignSpec, j: int, p: Parameter) -> int:
    if p.seed is not None:
        return p.seed
    # from the path, not the position: adding or reordering parameters keeps each one's draws
    key = int.from_bytes(hashlib.sha256(p.paths[0].encode()).digest()[:8], "little")
    return int(np.random.SeedSequence([spec.seed, key]).generate_state(1)[0])


def _draws(spec: CampaignSpec, j: int, p: Parameter, n: int) -> np.ndarray:
    """Draw s of parameter j for s in range(n), each from its own stream."""
    seed = _param_seed(spec, j, p)
    out = np.empty(n)
    d = p.dist_params
    for s in range(n):
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, s])))
        if p.distribution == "normal":
            out[s] = rng.normal(d["mean"], d["std"])
        elif p.distribution == "uniform":
            out[s] = rng.uniform(d["low"], d["high"])
        else:
            out[s] = rng.lognormal(d["mean"], d["sigma"])
    return out


def count_cases(spec: CampaignSpec) -> int:
    n = 1
    for p in spec.parameters:
        if p.kind != "random":
            n *= len(p.values)
    return n * (spec.samples or 1)


def expand_cases(spec: CampaignSpec) -> list[Case]:
    fixed = [p for p in spec.parameters if p.kind != "random"]
    random = [(j, p) for j, p in enumerate(spec.parameters) if p.kind == "random"]
    samples = spec.samples or 1
    draws = {j: _draws(spec, j, p, samples) for j, p in random}
    cases = []
    index = 0
    for point in itertools.product(*(p.values for p in fixed)):
        base = {}
        for p, v in zip(fixed, point):
            for path, x in zip(p.paths, v if len(p.paths) > 1 else (v,)):
                base[path] = _plain(x)
        for s in range(samples):
            values = dict(base)
            for j, p in random:
                values[p.paths[0]] = float(draws[j][s])
            seed = case_seed(spec.seed, index)
            cases.append(Case(index, case_id(spec.base_hash, values, seed), values, seed))
            index += 1
    return cases
