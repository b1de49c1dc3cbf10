# walktune speed library: 0.80 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.7798, fig5 0.7758, fig6 0.7818;
# cot_positive 0.1936, cot_elements 0.218, double support 0.1782 (means over the starts);
# floquet_max 0.1412; push margins (0.2 s at mid-stance) forward 381.2 N, backward 253.1 N;
# worst |torque| 256.2 N m.
# check starts: every start within +-0.03 m/s of 0.80
# check pushes: 6/6 pushes recovered
# check model_error: 98/100 model-error draws walked (>= 90 needed)
# made by: walktune library studies/speed_library.yaml --work-dir results/lib3 --out-dir results/lib3/speeds --workers 2 --timeout 4300 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.80
description: walktune speed library entry for 0.80 m/s in joints
th_b: 80.99614721708936
states:
  1: {k_d1: 350.59774919460517, k_d2: 902.7222735785894, k_d3: 25.607035559040806, k_d4: 11.561721665974678,
    b_d1: 41.845781964894464, b_d2: 299.30114730965215, b_d3: 5, b_d4: 7.522823262803644, th_l: 75.3793619150313,
    th_a: 0}
  2: {k_d1: 350.59774919460517, k_d2: 35.71196071154642, k_d3: 30, k_d4: 13.561018042151971, b_d1: 41.845781964894464,
    b_d2: 1, b_d3: 5, b_d4: 17.04572099935496, th_l: 112.81588236137262, th_a: 0}
  3: {k_d1: 350.59774919460517, k_d2: 83.77170345466232, k_d3: 0, k_d4: 5, b_d1: 41.845781964894464, b_d2: 1,
    b_d3: 2.130647929108596, b_d4: 1, th_l: 122, th_a: 6.790818964596989}
  4: {k_d1: 350.59774919460517, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 41.845781964894464, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.80
  trial: 57
  storage: results/lib3/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.8
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.7798120436529754, cot_positive: 0.18995087242840222, cot_elements: 0.21375275464683027,
          double_support: 0.1777759656041807, peak_torque: 256.0037052919205}
        fig5: {status: walking, speed: 0.775815541431975, cot_positive: 0.18855562817145882, cot_elements: 0.20916963824544194,
          double_support: 0.16223989288893695, peak_torque: 256.02350947197175}
        fig6: {status: walking, speed: 0.7818152189747348, cot_positive: 0.2021592403823997, cot_elements: 0.23095386084669675,
          double_support: 0.19460281416750752, peak_torque: 256.1927288109476}
      walked: true
      speed: 0.7791476013532285
      cot_positive: 0.1935552469940869
      cot_elements: 0.217958751246323
      double_support: 0.1782062242202084
      peak_torque: 256.1927288109476
      floquet_max: 0.14118572853081685
      push_forward: 381.25
      push_backward: 253.125
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 0.80
      figures: {}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 98/100 model-error draws walked (>= 90 needed)
      figures: {walked: 98, fell: 2, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --work-dir results/lib3 --out-dir results/lib3/speeds
      --workers 2 --timeout 4300 --no-progress
