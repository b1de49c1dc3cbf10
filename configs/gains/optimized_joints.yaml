# walktune optimize result (gradient refinement on the periodic gait): the CMA-ES best (tuned_efficient.yaml) refined by IPOPT on its periodic gait, joints,
# in two runs of rounds (each round restarts IPOPT on the simulated gait of the previous round's verified gains):
#   walktune optimize --actuation joints --gains configs/gains/tuned_efficient.yaml --space all --speed 0.81
#     --speed-tol 0.02 --max-iter 14 --rounds 10 --verify-initials fig5,fig6 --out results/opt/joints_rounds.yaml
#     (6 rounds, 84 iterations; verified stride cot 0.1864, 0.1837, 0.1788, 0.1762, 0.1745; 10 s stride reads;
#     joints_r1_best.yaml is a copy of its result)
#   walktune optimize --actuation joints --gains results/opt/joints_r1_best.yaml --space all --speed 0.81
#     --speed-tol 0.02 --max-iter 12 --rounds 10 --verify-initials fig5,fig6 --out results/opt/joints_cont.yaml
#     (6 rounds, 72 iterations, 227 s IPOPT CPU, load 4-5; verified 0.1747 (reaching the band's edge), 0.1731,
#     0.1700, 0.1675, 0.1667; round 6: the gait falls from fig6)
# Measured by the simulator (20 s, joints): walking from fig4, fig5 and fig6 at 0.7934 / 0.7947 / 0.7951 m/s,
# cot_positive 0.1688 / 0.1627 / 0.1680 (5-10 s), 0.1667 over the last stride from fig4 (NLP 0.1668), ground_pull 0,
# floquet_max 0.213 (monodromy of the NLP stride); heel-strike state 2.8e-4 from the NLP's orbit.
# Start (tuned_efficient.yaml): 0.8098 m/s, 0.1864 (5-10 s), 0.1891 (last stride). Target cot_positive <= 0.149:
# NOT met; on bounds: th_a@2 = -15 deg, k_d4@2 = 80 (4x Table II), th_l@2 0.1 deg above 107; the speed on the band's
# lower edge (0.79). Other starts (speeds/v0.81, speeds/v0.80, table2_fast, and this file continued; README, "Several
# starts") verified nothing lower from fig4, fig5 and fig6.
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: optimized_joints
description: walktune optimize from configs/gains/tuned_efficient.yaml in two runs of rounds (joints, 0.81 m/s)
th_b: 84.55236714660288
states:
  1: {k_d1: 382.95932809019484, k_d2: 715.494734738112, k_d3: 24.7241091486619, k_d4: 36.70010733615468,
    b_d1: 37.69250061832207, b_d2: 180.336553997995, b_d3: 5.006016499475661, b_d4: 10.56233730375822,
    th_l: 77.99426877303262, th_a: 4.369714776470394}
  2: {k_d1: 382.95932809019484, k_d2: 22.75603962881215, k_d3: 30.03609899685397, k_d4: 79.9999555505494,
    b_d1: 37.69250061832207, b_d2: 0.9815239228685437, b_d3: 5.006016499475661, b_d4: 22.748456982908003,
    th_l: 107.09137007838802, th_a: -14.995325252915316}
  3: {k_d1: 382.95932809019484, k_d2: 56.91200940538171, k_d3: 0, k_d4: 6.584670638962846, b_d1: 37.69250061832207,
    b_d2: 1.84573593974667, b_d3: 0.9212903182203073, b_d4: 0.8116934805239747, th_l: 124.35005409243627,
    th_a: 0.4147060468654509}
  4: {k_d1: 382.95932809019484, k_d2: 0, k_d3: 30.03609899685397, k_d4: 3.40426025013036, b_d1: 37.69250061832207,
    b_d2: 0, b_d3: 5.006016499475661, b_d4: 0.6173422505273514, th_l: null, th_a: 1.7754350753784218}
provenance:
  command: walktune optimize --actuation joints --gains results/opt/joints_r1_best.yaml --space all --speed
    0.81 --speed-tol 0.02 --max-iter 12 --rounds 10 --verify-initials fig5,fig6 --out results/opt/joints_cont.yaml
  start: results/opt/joints_r1_best.yaml
  actuation: joints
  target_speed: 0.81
  space: all
  speed_tol: 0.02
  objective: cot
  ipopt_status: Maximum_Iterations_Exceeded
  iterations: 72
  simulated:
    fig4: {speed: 0.7934263517738578, cot_positive: 0.16876047539779226, ground_pull: 0.0, stability: 0.11965395806501981,
      step_period: 1.0269780231762888, status: walking}
    fig5: {speed: 0.7946799471101519, cot_positive: 0.1626782848515157, ground_pull: 0.0, stability: 0.11270529079923175,
      step_period: 1.0269420095964001, status: walking}
    fig6: {speed: 0.7951188711244934, cot_positive: 0.16801060896605832, ground_pull: 0.0, stability: 0.6268201184733017,
      step_period: 1.0298611527370578, status: walking}
  nlp_cot: 0.16682136244130835
  floquet_max: 0.21316532376507183
  walktune_version: 0.1.0
