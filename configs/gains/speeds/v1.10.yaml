# walktune speed library: 1.10 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 1.1, fig5 1.1, fig6 1.105;
# cot_positive 0.238, cot_elements 0.2888, double support 0.1196 (means over the starts);
# floquet_max 0.119; push margins (0.2 s at mid-stance) forward 353.1 N, backward 575 N;
# worst |torque| 360.4 N m.
# check starts: every start within +-0.03 m/s of 1.10
# check pushes: 6/6 pushes recovered
# check model_error: 93/100 model-error draws walked (>= 90 needed)
# made by: walktune library studies/speed_library.yaml --speeds 0.9,1.0,1.1,1.2 --work-dir results/lib3 --out-dir results/lib3/speeds --workers 2 --timeout 3000 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v1.10
description: walktune speed library entry for 1.10 m/s in joints
th_b: 81.86911169369844
states:
  1: {k_d1: 318.4744288956212, k_d2: 1047.550659040217, k_d3: 48.07199169762375, k_d4: 5.4342920605837834,
    b_d1: 58.042396898820634, b_d2: 275.21899551061375, b_d3: 5, b_d4: 4.037735065427052, th_l: 74.37904493729891,
    th_a: 0}
  2: {k_d1: 318.4744288956212, k_d2: 23.11644113182171, k_d3: 30, k_d4: 20.82021423902903, b_d1: 58.042396898820634,
    b_d2: 1, b_d3: 5, b_d4: 24.2196812613926, th_l: 109.15908482033981, th_a: 0}
  3: {k_d1: 318.4744288956212, k_d2: 117.82820498725044, k_d3: 0, k_d4: 5, b_d1: 58.042396898820634, b_d2: 1,
    b_d3: 2.614534498401603, b_d4: 1, th_l: 122, th_a: 6.88549979474962}
  4: {k_d1: 318.4744288956212, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 58.042396898820634, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v1.10
  trial: 75
  storage: results/lib3/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 1.1
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 1.100172940323431, cot_positive: 0.23869666588307545, cot_elements: 0.28948965311661706,
          double_support: 0.11962957609547083, peak_torque: 360.3446575072457}
        fig5: {status: walking, speed: 1.0999964849796549, cot_positive: 0.23900992092244078, cot_elements: 0.290088455434699,
          double_support: 0.11962859807288417, peak_torque: 360.35798119576447}
        fig6: {status: walking, speed: 1.1050940457371186, cot_positive: 0.2364342508375582, cot_elements: 0.28691492434376187,
          double_support: 0.1196017766636425, peak_torque: 360.38013123352505}
      walked: true
      speed: 1.1017544903467347
      cot_positive: 0.23804694588102482
      cot_elements: 0.288831010965026
      double_support: 0.11961998361066584
      peak_torque: 360.38013123352505
      floquet_max: 0.11895525026575275
      push_forward: 353.125
      push_backward: 575.0
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 1.10
      figures: {}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 93/100 model-error draws walked (>= 90 needed)
      figures: {walked: 93, fell: 7, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --speeds 0.9,1.0,1.1,1.2 --work-dir results/lib3
      --out-dir results/lib3/speeds --workers 2 --timeout 3000 --no-progress
