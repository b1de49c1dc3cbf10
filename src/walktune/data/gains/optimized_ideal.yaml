# walktune optimize result (gradient refinement on the periodic gait): Table II refined by IPOPT on its periodic gait, ideal (Q_d of eq. (16) drives
# the model), in one run of rounds (each round restarts IPOPT on the simulated gait of the previous round's gains):
#   walktune optimize --actuation ideal --gains configs/gains/table2.yaml --space all --speed 0.81
#     --speed-tol 0.005 --max-iter 10 --rounds 12 --verify-initials fig5,fig6 --out results/opt/ideal_081.yaml
#   (9 rounds, 90 iterations, IPOPT 167 s CPU, load 2-3; round 1 reaches the band from Table II's 0.789 m/s; verified
#   stride cot 0.1439, 0.1411, 0.1328, 0.1278, 0.1226, 0.1168, 0.1100, 0.1081; round 9: its gait stalls from fig5)
# Measured by the simulator (20 s, ideal): walking from fig4, fig5 and fig6 at 0.8039 / 0.8039 / 0.8039 m/s,
# cot_positive 0.1120 / 0.1121 / 0.1120 (5-10 s), 0.1081 over the last stride from fig4 (NLP 0.1083), ground_pull
# 34 / 33 / 32 % (what the eq. (15) torques would need; Table II in ideal: 40 / 39 / 39 %), floquet_max 0.323
# (monodromy of the NLP stride); heel-strike state 3.0e-4 from the NLP's orbit.
# Table II in ideal (the start): 0.7894 / 0.7898 / 0.7909 m/s, cot_positive 0.1431 / 0.1430 / 0.1421 (5-10 s),
# 0.1402 (last stride). Target cot_positive < 0.143 at the optimiser's speed: met (0.1120 at 0.804 m/s).
# On bounds: th_l@1 = 53 deg (Table II - 15), th_a@1 = -15 deg, th_a@2 = -15.0 deg.
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: optimized_ideal
description: walktune optimize from configs/gains/table2.yaml in one run of rounds (ideal, 0.81 m/s)
th_b: 89.61230364404825
states:
  1: {k_d1: 295.25468327741163, k_d2: 523.9428514152202, k_d3: 32.46353076737052, k_d4: 24.037891869792368,
    b_d1: 27.670878117883156, b_d2: 351.96159868523955, b_d3: 5.41058846122842, b_d4: 20.91742176819456,
    th_l: 53.000577575074175, th_a: -14.998205517899986}
  2: {k_d1: 295.25468327741163, k_d2: 66.74528902852833, k_d3: 31.161632197644895, k_d4: 29.88519005683316,
    b_d1: 27.670878117883156, b_d2: 0.37031828055420385, b_d3: 4.371753699225249, b_d4: 35.84181007618484,
    th_l: 117.6082216505046, th_a: -14.975153838171398}
  3: {k_d1: 295.25468327741163, k_d2: 60.39244867703399, k_d3: 0, k_d4: 4.683378268783578, b_d1: 27.670878117883156,
    b_d2: 1.814592516858676, b_d3: 0.784820391489417, b_d4: 0.8622069767072467, th_l: 121.37574224721199,
    th_a: 13.076235723027843}
  4: {k_d1: 295.25468327741163, k_d2: 0, k_d3: 32.46353076737052, k_d4: 4.367708549450084, b_d1: 27.670878117883156,
    b_d2: 0, b_d3: 5.41058846122842, b_d4: 0.9797559935696105, th_l: null, th_a: -2.0693519740196673}
provenance:
  command: walktune optimize --actuation ideal --gains configs/gains/table2.yaml --space all --speed 0.81
    --speed-tol 0.005 --max-iter 10 --rounds 12 --verify-initials fig5,fig6 --out results/opt/ideal_081.yaml
  start: configs/gains/table2.yaml
  actuation: ideal
  target_speed: 0.81
  space: all
  speed_tol: 0.005
  objective: cot
  ipopt_status: Maximum_Iterations_Exceeded
  iterations: 90
  simulated:
    fig4: {speed: 0.8039088815673603, cot_positive: 0.11195162624483102, ground_pull: 0.3358351102753055,
      stability: 0.0031736997905312246, step_period: 0.8616259233400072, status: walking}
    fig5: {speed: 0.8039322087146098, cot_positive: 0.11207523956641154, ground_pull: 0.33263449798045697,
      stability: 0.02650375025437946, step_period: 0.8618576469957105, status: walking}
    fig6: {speed: 0.8038887557509018, cot_positive: 0.1119512020203451, ground_pull: 0.31941368866616693,
      stability: 0.010096791029139353, step_period: 0.8615723177302401, status: walking}
  nlp_cot: 0.10832346000788222
  floquet_max: 0.32258773006550145
  walktune_version: 0.1.0
