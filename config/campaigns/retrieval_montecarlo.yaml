# Monte Carlo of the Lyapunov retrieval (retrieval.yaml: 100 km to 1 km, 4 orbits, law sampled
# every 1 s): dispersed initial angles and rates, subsatellite mass and tether EA.
# The law is given the subsatellite's actual mass (the scenario's default: the controller takes
# the model's). Two dispersions the issue lists do nothing in this scenario, and are left out
# rather than reported as if they mattered (docs/campaigns.md):
#   - EA: with the tension-controlled reel (reel_mode: tension) the reel sets the tension and EA
#     only decides how much unstretched length it pays out; no metric here depends on it;
#   - sensor noise: the Lyapunov law reads the state, not a measurement (a scenario with a
#     measurement section and an estimating controller takes measurement.noise_std.* paths and
#     seed_path: measurement.seed for a fresh noise sequence per case).
# Run: tethersim sweep config/campaigns/retrieval_montecarlo.yaml (results: docs/campaigns.md)
name: retrieval_montecarlo
description: >
  1,000 retrievals with theta0, phi0 ~ N(5 deg, 1 deg), their rates ~ N(0, 0.005 deg/s) (7 % of
  the orbit rate), subsatellite mass ~ N(500 kg, 25 kg).
base_scenario: ../scenarios/retrieval.yaml
parameters:
  - {path: initial_state.theta_deg, kind: random, distribution: normal, params: {mean: 5.0, std: 1.0}}
  - {path: initial_state.phi_deg, kind: random, distribution: normal, params: {mean: 5.0, std: 1.0}}
  - {path: initial_state.theta_dot_deg_s, kind: random, distribution: normal,
     params: {mean: 0.0, std: 0.005}}
  - {path: initial_state.phi_dot_deg_s, kind: random, distribution: normal,
     params: {mean: 0.0, std: 0.005}}
  - {path: model.params.subsatellite_mass_kg, kind: random, distribution: normal,
     params: {mean: 500.0, std: 25.0}}
samples: 1000
seed: 2026
metrics: [max_tension_N, settling_time_orbits, events_slack, time_to_target_orbits,
          max_abs_theta_deg, max_abs_phi_deg, final_max_abs_angle_deg, final_length_m]
analysis:
  kind: summary
  metrics: [max_tension_N, settling_time_orbits, events_slack, time_to_target_orbits,
            max_abs_theta_deg, final_max_abs_angle_deg]
  bins: 40
output: ../../runs/campaigns/retrieval_montecarlo
executor: {kind: local}
