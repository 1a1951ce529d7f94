"""Lyapunov law (Abel 2006, eqs. 4.22-4.31): derivation checks and the thesis's runs."""


import numpy as np
import pytest

from tether_control.lyapunov import (
    PHASE_GAINS, LyapunovController, LyapunovParams, lyapunov_function, lyapunov_rate_closed_form,
)
from tether_sim.analysis import RunData, check_expectations, compute_metrics
from tether_base.errors import ParameterError
from tether_sim.inprocess import run_inprocess
from tether_sim.models import build_model
from tether_base.scenario import load_scenario

SCENARIOS = "config/scenarios"


@pytest.fixture(scope="module")
def model():
    return build_model("dumbbell3d", {})


def params(model, phase="retrieve", **kw):
    return LyapunovParams(phase=phase, target_length_m=kw.pop("target", 1e3),
                          reference_length_m=1e5,
                          subsatellite_mass_kg=model.params.subsatellite_mass_kg,
                          mean_motion_rad_s=model.params.orbit.mean_motion_rad_s, **kw)


def random_states(model, count, seed=3):
    rng = np.random.default_rng(seed)
    n = model.params.orbit.mean_motion_rad_s
    for _ in range(count):
        yield model.initial_state(theta_rad=rng.uniform(-0.6, 0.6), phi_rad=rng.uniform(-0.5, 0.5),
                                  r_m=rng.uniform(2e3, 1e5),
                                  theta_dot_rad_s=rng.uniform(-0.3, 0.3) * n,
                                  phi_dot_rad_s=rng.uniform(-0.3, 0.3) * n,
                                  r_dot_m_s=rng.uniform(-20, 20))


def test_table1_gain_sets():
    # Abel 2006, sec. 4.1.2, Table 1
    assert PHASE_GAINS["retrieve"].k1 == 0.93 and PHASE_GAINS["retrieve"].k3 == 2.85
    assert PHASE_GAINS["deploy"].k1 == 1.0941 and PHASE_GAINS["deploy"].k2 == 0.0077
    assert PHASE_GAINS["stationkeep"] == PHASE_GAINS["retrieve"]


def test_vdot_along_the_model_equals_closed_form(model):
    """V' from the gradient of V times the model's dynamics equals -K3 l'^2 - K4 (l^2+K2) p'^2."""
    n = model.params.orbit.mean_motion_rad_s
    for phase in ("retrieve", "deploy"):
        p = params(model, phase, target=5e4)
        ctrl = LyapunovController(p)
        checked = 0
        for x in random_states(model, 40):
            q, qd = x[:3], x[3:6]
            cmd = ctrl.command_at(q, qd, n)
            if cmd.saturated.any():
                continue
            checked += 1
            xdot = model.rhs(0.0, x, cmd.values)
            grad = np.zeros(6)
            for j in range(6):
                h = 1e-6 * max(abs(x[j]), 1e-3 if j != 2 else 1.0)
                xp, xm = x.copy(), x.copy()
                xp[j] += h
                xm[j] -= h
                grad[j] = (lyapunov_function(xp[:3], xp[3:6], n, p)
                           - lyapunov_function(xm[:3], xm[3:6], n, p)) / (2 * h)
            v_dot_tau = grad @ xdot[:6] / n  # d/dtau = (1/n) d/dt
            assert v_dot_tau == pytest.approx(lyapunov_rate_closed_form(q, qd, n, p),
                                              rel=1e-5, abs=1e-12)
            assert v_dot_tau <= 1e-12
        assert checked > 10


def test_dimensional_and_nondimensional_forms_agree_on_circular_orbit(model):
    n = model.params.orbit.mean_motion_rad_s
    dim = LyapunovController(params(model))
    nondim = LyapunovController(params(model, form="nondimensional"))
    for x in random_states(model, 20):
        a = dim.command_at(x[:3], x[3:6], n).values
        b = nondim.command_at(x[:3], x[3:6], n).values
        assert a == pytest.approx(b, rel=1e-12, abs=1e-12)


def test_tension_clipped_at_zero_and_thrust_at_limit(model):
    n = model.params.orbit.mean_motion_rad_s
    ctrl = LyapunovController(params(model, "deploy", target=1e5, thrust_max_N=0.5))
    cmd = ctrl.command_at([0.0, 0.1, 1e3], [0.0, -0.5 * n, 0.0], n)  # short, at rest: law < 0
    assert cmd.values[0] == 0.0 and cmd.saturated[0]
    assert cmd.values[1] == 0.5 and cmd.saturated[1]


def test_equilibrium_tension_closed_form(model):
    # at rest at the target, T = 3 m n^2 r_f (Abel eq. 4.30 with every rate zero)
    n = model.params.orbit.mean_motion_rad_s
    ctrl = LyapunovController(params(model, "stationkeep", target=1e5))
    cmd = ctrl.command_at([0.0, 0.0, 1e5], [0.0, 0.0, 0.0], n)
    assert cmd.values[0] == pytest.approx(3 * 500.0 * n**2 * 1e5, rel=1e-14)


@pytest.mark.parametrize("field, kw", [
    ("controller.params.phase", {"phase": "hover"}),
    ("controller.params.target_length_m", {"target_length_m": -1.0}),
    ("controller.params.gains.k3", {"gains": None, "k3": -1}),
])
def test_bad_controller_parameters_name_the_field(model, field, kw):
    from tether_control.lyapunov import LyapunovGains

    with pytest.raises(ParameterError, match=field.replace(".", r"\.")):
        if "k3" in kw:
            LyapunovGains(k1=1, k2=0, k3=kw["k3"], k4=1)
        else:
            base = dict(phase="retrieve", target_length_m=1e3, reference_length_m=1e5,
                        subsatellite_mass_kg=500.0)
            base.update(kw)
            LyapunovParams(**base)


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name in ("retrieval", "deployment", "stationkeeping"):
        scenario = load_scenario(f"{SCENARIOS}/{name}.yaml")
        out[name] = (scenario, RunData.from_record(run_inprocess(scenario), scenario.source_yaml))
    return out


@pytest.mark.parametrize("name", ["retrieval", "deployment", "stationkeeping"])
def test_scenario_meets_its_expect_block(runs, name):
    scenario, data = runs[name]
    rows = check_expectations(compute_metrics(data, scenario), scenario.expect)
    assert rows and all(r["ok"] for r in rows), rows


@pytest.mark.parametrize("name", ["retrieval", "deployment", "stationkeeping"])
def test_lyapunov_function_never_increases_where_unclipped(runs, name):
    scenario, data = runs[name]
    model = scenario.build_model()
    p = scenario.build_controller(model).params
    n = model.params.orbit.mean_motion_rad_s
    v = np.array([lyapunov_function(q, qd, n, p) for q, qd in zip(data.q, data.q_dot)])
    clipped = data.command_saturated.any(axis=1)
    # an interval counts where the law was not clipped at its start and end (zero-order hold)
    free = ~clipped[:-1] & ~clipped[1:]
    increase = np.diff(v)[free]
    assert free.sum() > 1000
    assert increase.max() <= 1e-9 * v[0]
    assert v[-1] < 1e-3 * v[0]
    assert data.tension_N.min() >= 0.0


def test_ocr_sign_of_k2_term_diverges_where_derived_sign_converges(monkeypatch, runs):
    """Why the K2 sign of eq. (4.25) was re-derived: with '+' the retrieval fails."""
    import tether_control.lyapunov as lyap
    from tether_base.errors import SimulationError

    scenario, data = runs["retrieval"]
    assert abs(data.coordinate("r")[-1] - 1e3) < 100.0
    packed = lyap.LyapunovParams.packed

    def flipped(self):
        c = packed(self)
        c[lyap.C_K2] *= -1.0
        return c

    monkeypatch.setattr(lyap.LyapunovParams, "packed", flipped)
    try:
        record = run_inprocess(scenario)
        final_r = record.states[-1]["q"][2]
        assert abs(final_r - 1e3) > 100.0
    except SimulationError:
        pass  # the separation collapses and the integration gives up: also a failure of the law
