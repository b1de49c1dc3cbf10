# walktune speed library: 0.70 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.6928, fig5 0.6932, fig6 0.6922;
# cot_positive 0.1901, cot_elements 0.201, double support 0.2111 (means over the starts);
# floquet_max 0.1747; push margins (0.2 s at mid-stance) forward 328.1 N, backward 434.4 N;
# worst |torque| 189.6 N m.
# check starts: every start within +-0.03 m/s of 0.70
# check pushes: 6/6 pushes recovered
# check model_error: 100/100 model-error draws walked (>= 90 needed)
# made by: walktune library studies/speed_library.yaml --speeds 0.9,0.7,1.0,0.6 --workers 2 --timeout 1500 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.70
description: walktune speed library entry for 0.70 m/s in joints
th_b: 79.92848474089607
states:
  1: {k_d1: 314.94593956387797, k_d2: 771.7744519718254, k_d3: 46.743235551383286, k_d4: 5.917926320006217,
    b_d1: 47.21126894151428, b_d2: 204.14732183408117, b_d3: 5, b_d4: 15, th_l: 79.42710731538111, th_a: 0}
  2: {k_d1: 314.94593956387797, k_d2: 29.164371835725458, k_d3: 30, k_d4: 17.093084288769887, b_d1: 47.21126894151428,
    b_d2: 1, b_d3: 5, b_d4: 15, th_l: 111.79199250300306, th_a: 0}
  3: {k_d1: 314.94593956387797, k_d2: 73.7182203293947, k_d3: 0, k_d4: 5, b_d1: 47.21126894151428, b_d2: 1,
    b_d3: 1.6978518200322865, b_d4: 1, th_l: 122, th_a: 2.9427541259915873}
  4: {k_d1: 314.94593956387797, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 47.21126894151428, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.70
  trial: 47
  storage: results/library/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.7
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.6928279875365704, cot_positive: 0.19116089189791072, cot_elements: 0.20213550064684782,
          double_support: 0.21106659693150043, peak_torque: 189.55267703898014}
        fig5: {status: walking, speed: 0.6932013019215634, cot_positive: 0.18727577663542644, cot_elements: 0.1974886483804553,
          double_support: 0.21106792552957324, peak_torque: 189.5501912217384}
        fig6: {status: walking, speed: 0.6922341798171662, cot_positive: 0.19178618246243875, cot_elements: 0.20325516005505165,
          double_support: 0.2110683281423981, peak_torque: 189.54972327606762}
      walked: true
      speed: 0.6927544897584332
      cot_positive: 0.1900742836652586
      cot_elements: 0.20095976969411825
      double_support: 0.2110676168678239
      peak_torque: 189.55267703898014
      floquet_max: 0.17473484223176064
      push_forward: 328.125
      push_backward: 434.375
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 0.70
      figures: {}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 100/100 model-error draws walked (>= 90 needed)
      figures: {walked: 100, fell: 0, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --speeds 0.9,0.7,1.0,0.6 --workers 2 --timeout
      1500 --no-progress
