# Largest orbit eccentricity for which the Lyapunov-controlled deployment stays regular.
# Abel 2006, sec. 4.1.3: e = 0.564 for the deployment (the thesis's figs. 4.7-4.17).
# Run: tethersim sweep config/campaigns/eccentricity_deployment.yaml (results: docs/campaigns.md)
#
# Regularity criterion (stated, checked by the analysis): a run is regular when the in-plane
# angle stays within |theta| < 90 deg for the whole run, i.e. the tether never passes the local
# horizontal and the subsatellite never circles the base satellite (Abel sec. 4.1.3: past the
# limit "the limit cycle ceases and drifts towards a positive increase of the in-plane angle",
# "the subsatellite is circling around the base satellite"). Reaching the target length is
# not required: Abel notes the large-eccentricity deployments "never reach the desired steady
# state". The answer is the largest e for which that run and every run at a smaller e are regular.
#
# Eccentricity at a fixed perigee (220 km altitude, radius 6,590 km): a = 6,590 km / (1 - e).
# The model refuses an orbit whose perigee is inside the Earth, and at the scenario's
# a = 6,590 km that allows e < 0.033 only. In true-anomaly time the closed loop depends on e
# alone (the dimensional law uses the current orbit rate), so fixing the perigee instead of a
# changes the run's duration in seconds, not its libration.
name: eccentricity_deployment
description: >
  Lyapunov deployment of deployment_thesis.yaml (law sampled every 0.1 s, converged to the thesis's
  continuous law; Table 1 gains, 5 deg initial angles, out-of-plane thrusters on) on elliptic
  orbits, e = 0 to 0.70 in steps of 0.01, starting at perigee as the thesis does.
base_scenario: ../scenarios/deployment_thesis.yaml
parameters:
  - paths: [model.params.orbit.eccentricity, model.params.orbit.semi_major_axis_m]
    kind: list
    values:   # [e, a = 6590000 m / (1 - e)]
      - [0.00, 6590000.0]
      - [0.01, 6656565.7]
      - [0.02, 6724489.8]
      - [0.03, 6793814.4]
      - [0.04, 6864583.3]
      - [0.05, 6936842.1]
      - [0.06, 7010638.3]
      - [0.07, 7086021.5]
      - [0.08, 7163043.5]
      - [0.09, 7241758.2]
      - [0.10, 7322222.2]
      - [0.11, 7404494.4]
      - [0.12, 7488636.4]
      - [0.13, 7574712.6]
      - [0.14, 7662790.7]
      - [0.15, 7752941.2]
      - [0.16, 7845238.1]
      - [0.17, 7939759.0]
      - [0.18, 8036585.4]
      - [0.19, 8135802.5]
      - [0.20, 8237500.0]
      - [0.21, 8341772.2]
      - [0.22, 8448717.9]
      - [0.23, 8558441.6]
      - [0.24, 8671052.6]
      - [0.25, 8786666.7]
      - [0.26, 8905405.4]
      - [0.27, 9027397.3]
      - [0.28, 9152777.8]
      - [0.29, 9281690.1]
      - [0.30, 9414285.7]
      - [0.31, 9550724.6]
      - [0.32, 9691176.5]
      - [0.33, 9835820.9]
      - [0.34, 9984848.5]
      - [0.35, 10138461.5]
      - [0.36, 10296875.0]
      - [0.37, 10460317.5]
      - [0.38, 10629032.3]
      - [0.39, 10803278.7]
      - [0.40, 10983333.3]
      - [0.41, 11169491.5]
      - [0.42, 11362069.0]
      - [0.43, 11561403.5]
      - [0.44, 11767857.1]
      - [0.45, 11981818.2]
      - [0.46, 12203703.7]
      - [0.47, 12433962.3]
      - [0.48, 12673076.9]
      - [0.49, 12921568.6]
      - [0.50, 13180000.0]
      - [0.51, 13448979.6]
      - [0.52, 13729166.7]
      - [0.53, 14021276.6]
      - [0.54, 14326087.0]
      - [0.55, 14644444.4]
      - [0.56, 14977272.7]
      - [0.57, 15325581.4]
      - [0.58, 15690476.2]
      - [0.59, 16073170.7]
      - [0.60, 16475000.0]
      - [0.61, 16897435.9]
      - [0.62, 17342105.3]
      - [0.63, 17810810.8]
      - [0.64, 18305555.6]
      - [0.65, 18828571.4]
      - [0.66, 19382352.9]
      - [0.67, 19969697.0]
      - [0.68, 20593750.0]
      - [0.69, 21258064.5]
      - [0.70, 21966666.7]
metrics: [max_abs_theta_deg, final_theta_deg, max_abs_phi_deg, time_to_target_orbits,
          final_length_m, max_tension_N]
analysis:
  kind: threshold
  x: model.params.orbit.eccentricity
  regular:
    - {metric: max_abs_theta_deg, max: 90.0}
output: ../../runs/campaigns/eccentricity_deployment
executor: {kind: local}
