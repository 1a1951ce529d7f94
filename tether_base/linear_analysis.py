"""Linear analysis of a model at an operating point: the systems `tethersim linearize` reports.

A model that linearizes names, in its `ModelPlug.linear_analysis`, a function
    function(model, x0, at) -> [LinearSystem, ...]
(x0: the scenario's initial state; at: "equilibrium", "initial" or None for the model's own
choice). Each `LinearSystem` is one x' = A x + B u in well-scaled variables the model's
function chooses and names (`state_units`, `input_units`, `notes`). Everything here is plain
numpy on those matrices, so no scaling is decided twice: Kalman ranks (on A / rho, rho the
spectral radius) with their PBH margins; why and how ranks are judged: docs/linearize.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tether_base.errors import ParameterError

__all__ = ["RANK_RTOL", "LinearSystem", "controllability_matrix", "observability_matrix", "rank",
           "controllability_rank", "observability_rank", "pbh_margin", "selection_matrix",
           "eigenvalues_in_orbit_rate", "analyse", "report", "format_report",
           "format_eigenvalues"]

RANK_RTOL = 1e-9  # singular values above this times the largest count toward the rank

OPERATING_POINTS = ("equilibrium", "initial")


@dataclass(frozen=True)
class LinearSystem:
    """x' = a x + b u of one model at one operating point, in the variables named here.

    time_unit_s: the unit of time of ' in seconds (1/omega for tau = omega t, 1.0 for s), so
    eigenvalues in units of the orbit rate are eig(a) / (time_unit_s * orbit_rate_rad_s).
    input_sets: {name: input names}, the columns of b each set drives;
    output_sets: {name: state names}, the states each set measures (C selects them).
    compared_to: label of another system of the same report whose ranks the text shows in a
    second column beside this one's (the note's printed matrices beside the exact ones).
    """

    model: str
    label: str
    operating_point: str
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    a: np.ndarray
    b: np.ndarray
    time_unit: str
    time_unit_s: float
    orbit_rate_rad_s: float
    input_sets: dict[str, tuple[str, ...]]
    output_sets: dict[str, tuple[str, ...]]
    state_units: tuple[str, ...] = ()
    input_units: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    compared_to: str | None = None
    extra: dict = field(default_factory=dict)  # JSON-ready facts of the point (lengths, ...)

    def __post_init__(self):
        a, b = np.asarray(self.a, float), np.asarray(self.b, float)
        n, m = len(self.state_names), len(self.input_names)
        where = f"linear system {self.label!r} of {self.model}"
        if a.shape != (n, n):
            raise ParameterError(f"{where}: a", f"shape {a.shape}",
                                 f"({n}, {n}) for {self.state_names}")
        if b.shape != (n, m):
            raise ParameterError(f"{where}: b", f"shape {b.shape}",
                                 f"({n}, {m}) for {self.input_names}")
        for what, sets, known in (("input_sets", self.input_sets, self.input_names),
                                  ("output_sets", self.output_sets, self.state_names)):
            for name, members in sets.items():
                unknown = [x for x in members if x not in known]
                if unknown or not members:
                    raise ParameterError(f"{where}: {what}[{name!r}]", list(members),
                                         f"a non-empty list among {list(known)}")
        for what, units, names in (("state_units", self.state_units, self.state_names),
                                   ("input_units", self.input_units, self.input_names)):
            if units and len(units) != len(names):
                raise ParameterError(f"{where}: {what}", list(units),
                                     f"one per name of {list(names)}")
        if not (self.time_unit_s > 0 and self.orbit_rate_rad_s > 0):
            raise ParameterError(f"{where}: time_unit_s, orbit_rate_rad_s",
                                 (self.time_unit_s, self.orbit_rate_rad_s), "numbers > 0")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)


def controllability_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[B, AB, ..., A^(n-1) B]."""
    blocks = [np.asarray(b, float)]
    for _ in range(a.shape[0] - 1):
        blocks.append(a @ blocks[-1])
    return np.hstack(blocks)


def observability_matrix(a: np.ndarray, c: np.ndarray) -> np.ndarray:
    """[C; CA; ...; C A^(n-1)]."""
    return controllability_matrix(a.T, c.T).T


def rank(matrix: np.ndarray, rtol: float = RANK_RTOL) -> int:
    """Numerical rank: singular values above rtol times the largest (meaningful for the scaled
    matrices, module docstring)."""
    s = np.linalg.svd(matrix, compute_uv=False)
    return int(np.sum(s > rtol * s[0])) if s.size and s[0] > 0 else 0


def _spectral_scale(a: np.ndarray) -> float:
    """rho of the module docstring: the spectral radius, else ||A||_2 (nilpotent A), else 1."""
    rho = float(np.abs(np.linalg.eigvals(a)).max()) if a.size else 0.0
    if rho <= 1e-12:
        rho = float(np.linalg.norm(a, 2)) if a.size else 0.0
    return rho if rho > 1e-12 else 1.0


def controllability_rank(a: np.ndarray, b: np.ndarray, rtol: float = RANK_RTOL) -> int:
    """Kalman rank of (A, B), computed on A / rho (module docstring)."""
    return rank(controllability_matrix(a / _spectral_scale(a), b), rtol)


def observability_rank(a: np.ndarray, c: np.ndarray, rtol: float = RANK_RTOL) -> int:
    """Kalman rank of (A, C), computed on A / rho (module docstring)."""
    return rank(observability_matrix(a / _spectral_scale(a), c), rtol)


def pbh_margin(a: np.ndarray, b: np.ndarray) -> float:
    """min over the eigenvalues s of A of the smallest singular value of [A - s I, B]: 0 for an
    uncontrollable mode (Popov-Belevitch-Hautus), small for a mode the input barely reaches.
    For observability pass (A^T, C^T)."""
    n = a.shape[0]
    return float(min(np.linalg.svd(np.hstack((a - s * np.eye(n), b)), compute_uv=False)[-1]
                     for s in np.linalg.eigvals(a)))


def selection_matrix(names, chosen) -> np.ndarray:
    """C whose rows pick the states `chosen` (names or indices) out of `names`."""
    names = list(names)
    c = np.zeros((len(chosen), len(names)))
    for k, x in enumerate(chosen):
        c[k, x if isinstance(x, (int, np.integer)) else names.index(x)] = 1.0
    return c


def eigenvalues_in_orbit_rate(system: LinearSystem) -> np.ndarray:
    """Eigenvalues of A in units of the orbit rate, sorted by real part then imaginary part."""
    z = np.linalg.eigvals(system.a) / (system.time_unit_s * system.orbit_rate_rad_s)
    return np.sort_complex(z)


def analyse(system: LinearSystem) -> dict:
    """{"eigenvalues": array, "controllability": {set: (rank, pbh)}, "observability": {...}}."""
    n = system.a.shape[0]
    names = list(system.input_names)
    ctrl = {}
    for set_name, inputs in system.input_sets.items():
        b = system.b[:, [names.index(u) for u in inputs]]
        ctrl[set_name] = (controllability_rank(system.a, b), pbh_margin(system.a, b))
    obs = {}
    for set_name, states in system.output_sets.items():
        c = selection_matrix(system.state_names, states)
        obs[set_name] = (observability_rank(system.a, c), pbh_margin(system.a.T, c.T))
    assert all(r <= n for r, _ in (*ctrl.values(), *obs.values()))
    return {"eigenvalues": eigenvalues_in_orbit_rate(system), "controllability": ctrl,
            "observability": obs}


def _finite(v: float):
    return float(v) if math.isfinite(v) else None


def report(systems) -> dict:
    """The whole analysis as JSON-ready data: matrices as nested lists, eigenvalues as [re, im]
    pairs in units of the orbit rate, every rank with its size n and PBH margin."""
    out = []
    for s in systems:
        r = analyse(s)
        n = s.a.shape[0]
        out.append({
            "model": s.model, "label": s.label, "operating_point": s.operating_point,
            "state_names": list(s.state_names), "state_units": list(s.state_units),
            "input_names": list(s.input_names), "input_units": list(s.input_units),
            "time_unit": s.time_unit, "time_unit_s": s.time_unit_s,
            "orbit_rate_rad_s": s.orbit_rate_rad_s,
            "a": s.a.tolist(), "b": s.b.tolist(),
            "eigenvalue_unit": "orbit rate (rad/s / orbit_rate_rad_s)",
            "eigenvalues": [[float(z.real), float(z.imag)] for z in r["eigenvalues"]],
            "controllability": [
                {"input_set": k, "inputs": list(s.input_sets[k]), "rank": rk, "n": n,
                 "controllable": rk == n, "pbh_margin": _finite(m)}
                for k, (rk, m) in r["controllability"].items()],
            "observability": [
                {"output_set": k, "states": list(s.output_sets[k]), "rank": rk, "n": n,
                 "observable": rk == n, "pbh_margin": _finite(m)}
                for k, (rk, m) in r["observability"].items()],
            "compared_to": s.compared_to, "notes": list(s.notes), **s.extra,
        })
    return {"rank_rtol": RANK_RTOL,
            "rank_rule": "singular values of the Kalman matrix of (A / rho, B), rho the spectral "
                         "radius of A, above rank_rtol times the largest",
            "pbh_margin": "min over eigenvalues s of A of sigma_min([A - s I, B]) (observability: "
                          "[A^T - s I, C^T]), in the system's units; 0 = a mode out of reach",
            "systems": out}


def format_eigenvalues(z, tol: float = 1e-6) -> str:
    """Conjugate pairs once (±im i, re ± im i), real pairs ±r, by size."""
    z = [complex(v) for v in z]
    used = [False] * len(z)
    parts = []
    order = sorted(range(len(z)), key=lambda i: (abs(z[i]), -z[i].real, -z[i].imag))
    for i in order:
        if used[i]:
            continue
        used[i] = True
        v = z[i]
        scale = tol * max(1.0, abs(v))
        mate = (v.conjugate() if abs(v.imag) > scale else -v.real)
        j = next((k for k in order if not used[k] and abs(z[k] - mate) <= scale), None)
        if abs(v.imag) <= scale:
            if j is not None:
                used[j] = True
                parts.append(f"±{abs(v.real):.4f}" if abs(v.real) > scale else "0 (double)")
            else:
                parts.append(f"{v.real:+.4f}" if abs(v.real) >= 1e-3 else f"{v.real:+.3g}")
        else:
            if j is not None:
                used[j] = True
            re = v.real if abs(v.real) > scale else 0.0
            shown = f"{re:+.4f}" if abs(re) >= 1e-3 else f"{re:+.3g}"  # a slow drift stays visible
            parts.append(f"±{abs(v.imag):.4f}i" if re == 0.0 else f"{shown} ± {abs(v.imag):.4f}i")
    return ", ".join(parts)


def _matrix_lines(name: str, m: np.ndarray, rows, cols) -> list[str]:
    width = max(10, *(len(c) for c in cols)) + 1
    lines = [f"  {name}:", "    " + " " * 12 + "".join(f"{c:>{width}}" for c in cols)]
    for r, row in zip(rows, m):
        lines.append(f"    {r:>12}" + "".join(f"{v:>{width}.4g}" if v != 0 else f"{'0':>{width}}"
                                                for v in row))
    return lines


def _table(head, rows) -> list[str]:
    widths = [max(len(str(c)) for c in col) for col in zip(head, *rows)]
    return ["    " + "  ".join(f"{c:<{w}}" for c, w in zip(row, widths)).rstrip()
            for row in (head, *rows)]


def format_report(systems, matrices: bool = True) -> str:
    """Text for people: per system its point, units, eigenvalues, the rank tables (with the
    compared system's ranks in a second column) and, with `matrices`, A and B."""
    systems = list(systems)
    by_label = {s.label: s for s in systems}
    results = {s.label: analyse(s) for s in systems}
    shown_beside = {s.compared_to for s in systems if s.compared_to in by_label}
    lines = []
    for s in systems:
        r = results[s.label]
        n = s.a.shape[0]
        lines.append(f"{s.model} {s.label} at the {s.operating_point}: {n} states, "
                     f"time unit {s.time_unit}, orbit rate {s.orbit_rate_rad_s:.6g} rad/s")
        if s.state_units:
            lines.append("  states: " + ", ".join(
                f"{x} [{u}]" for x, u in zip(s.state_names, s.state_units)))
        if s.input_units:
            lines.append("  inputs: " + ", ".join(
                f"{x} [{u}]" for x, u in zip(s.input_names, s.input_units)))
        for note in s.notes:
            lines.append(f"  note: {note}")
        lines.append("  eigenvalues (units of the orbit rate): "
                     + format_eigenvalues(r["eigenvalues"]))
        if s.label in shown_beside:
            lines.append("  ranks: in the second column of the tables of "
                         + ", ".join(o.label for o in systems if o.compared_to == s.label))
        else:
            other = by_label.get(s.compared_to)
            theirs = results[other.label] if other is not None else None
            for kind, sets, what in (("controllability", s.input_sets, "input set"),
                                     ("observability", s.output_sets, "output set")):
                head = [what, "of", f"{s.label}: rank/n, PBH" if theirs else "rank/n, PBH"] + (
                    [f"{other.label}: rank/n, PBH"] if theirs else [])
                rows = []
                for k, members in sets.items():
                    rk, m = r[kind][k]
                    row = [k, ", ".join(members), f"{rk}/{n}, {m:.2g}"]
                    if theirs:
                        t = theirs[kind].get(k)
                        row.append(f"{t[0]}/{other.a.shape[0]}, {t[1]:.2g}" if t else "-")
                    rows.append(row)
                lines.append(f"  {kind}:")
                lines += _table(head, rows)
        if matrices:
            lines += _matrix_lines("A", s.a, s.state_names, s.state_names)
            lines += _matrix_lines("B", s.b, s.state_names, s.input_names)
        lines.append("")
    lines.append(f"rank: singular values of the Kalman matrix of (A / spectral radius, B) above "
                 f"{RANK_RTOL:g} of the largest; "
                 "PBH: min_s sigma_min([A - s I, B]) (observability [A^T - s I, C^T]), 0 = a mode "
                 "out of reach")
    return "\n".join(lines)
