# Warm start of studies/robot_v0.81.yaml (a 0.81 m/s gait for the human_scale robot profile).
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: robot_v0.81_start
description: 'warm start of studies/robot_v0.81.yaml: v0.81 re-tuned on flat ground under human_scale
  (two staged CMA-ES runs)'
th_b: 82.79128781215051
states:
  1: {k_d1: 401.69381951709005, k_d2: 702.5317953668057, k_d3: 45.18667070967078, k_d4: 10.4375021028082,
    b_d1: 20.195675472162133, b_d2: 126.3698650831969, b_d3: 5, b_d4: 4.904060316885577, th_l: 78.3241159969304,
    th_a: 0}
  2: {k_d1: 401.69381951709005, k_d2: 16.122045712542153, k_d3: 30, k_d4: 6.946706776224684, b_d1: 20.195675472162133,
    b_d2: 1, b_d3: 5, b_d4: 12.931365158703244, th_l: 118.59309978799824, th_a: 0}
  3: {k_d1: 401.69381951709005, k_d2: 89.71502146701991, k_d3: 0, k_d4: 5, b_d1: 20.195675472162133, b_d2: 1,
    b_d3: 1.0388389590668834, b_d4: 1, th_l: 118.53580712022966, th_a: 27.626738755033397}
  4: {k_d1: 401.69381951709005, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 20.195675472162133, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  derived_from: configs/gains/speeds/v0.81.yaml
  stages: ['v0.81 with th_a@3 6.4 -> 25 deg (the swing toe scuffed: v0.81 falls from fig4 at 1.66 s) and
      k_d1 375 -> 600', 'CMA-ES (pycma, sigma0 0.2, seed 81, the space of studies/robot_v0.81.yaml without th_a@1 and th_a@2) from
      it on fig4 and fig5 (10 s each) under human_scale, min cot at 0.81 +- 0.02 m/s: trial 500 (0.83
      m/s, cot_positive 0.193 / 0.189)', 'CMA-ES (sigma0 0.1, seed 3) from that trial, the same scenarios:
      trial 87, this file']
  measured:
    fig4: {status: walking, speed: 0.8084, cot_positive: 0.1887}
    fig5: {status: walking, speed: 0.8102, cot_positive: 0.1767}
  why: on flat ground it walks at 0.81 m/s under the profile at Table II's cost (mean cot_positive 0.183); on rough ground (sigma
    10 mm) it falls within a few steps, which studies/robot_v0.81.yaml's family scenario is for
