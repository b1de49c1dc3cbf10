# walktune speed library: 0.81 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.8192, fig5 0.821, fig6 0.8131;
# cot_positive 0.2296, cot_elements 0.2359, double support 0.1932 (means over the starts);
# floquet_max 0.03658; push margins (0.2 s at mid-stance) forward 550 N, backward 440.6 N;
# worst |torque| 216.4 N m.
# check starts: every start within +-0.03 m/s of 0.81
# check pushes: 6/6 pushes recovered
# check model_error: 90/100 model-error draws walked (>= 90 needed)
# made by: walktune library studies/speed_library.yaml --workers 2 --timeout 1680 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.81
description: walktune speed library entry for 0.81 m/s in joints
th_b: 81.74779069331606
states:
  1: {k_d1: 258.41788136937987, k_d2: 753.8070692469448, k_d3: 32.82015029421053, k_d4: 8.00350197050134,
    b_d1: 70.63556198125558, b_d2: 242.41380040581188, b_d3: 5, b_d4: 15, th_l: 74.98450621218028, th_a: 0}
  2: {k_d1: 258.41788136937987, k_d2: 28.457841158248335, k_d3: 30, k_d4: 9.986432563665636, b_d1: 70.63556198125558,
    b_d2: 1, b_d3: 5, b_d4: 15, th_l: 106.5271464198004, th_a: 0}
  3: {k_d1: 258.41788136937987, k_d2: 85.3265643352174, k_d3: 0, k_d4: 5, b_d1: 70.63556198125558, b_d2: 1,
    b_d3: 1.511782580165222, b_d4: 1, th_l: 122, th_a: 4.354097659424329}
  4: {k_d1: 258.41788136937987, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 70.63556198125558, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.81
  trial: 134
  storage: results/library/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.81
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.819165965824745, cot_positive: 0.228980322899885, cot_elements: 0.2358360691162988,
          double_support: 0.19479929127477652, peak_torque: 216.4123258565306}
        fig5: {status: walking, speed: 0.8209932077006492, cot_positive: 0.2263120733404702, cot_elements: 0.23208758759501377,
          double_support: 0.1948065293430053, peak_torque: 216.41173115388298}
        fig6: {status: walking, speed: 0.8130741251228947, cot_positive: 0.23340268196459069, cot_elements: 0.2396813938985196,
          double_support: 0.18999088057772248, peak_torque: 216.41131969937183}
      walked: true
      speed: 0.8177444328827629
      cot_positive: 0.2295650260683153
      cot_elements: 0.23586835020327737
      double_support: 0.19319890039850143
      peak_torque: 216.4123258565306
      floquet_max: 0.03657517382238016
      push_forward: 550.0
      push_backward: 440.625
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 0.81
      figures: {}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 90/100 model-error draws walked (>= 90 needed)
      figures: {walked: 90, fell: 10, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --workers 2 --timeout 1680 --no-progress
