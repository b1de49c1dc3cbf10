# walktune speed library: 0.70 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.6971, fig5 0.6952, fig6 0.7014;
# cot_positive 0.1755, cot_elements 0.2054, double support 0.1845 (means over the starts);
# floquet_max 0.1976; push margins (0.2 s at mid-stance) forward 315.6 N, backward 121.9 N;
# worst |torque| 283.1 N m.
# check starts: every start within +-0.03 m/s of 0.70
# check pushes: 6/6 pushes recovered
# check model_error: 97/100 model-error draws walked (>= 90 needed)
# made by: walktune library studies/speed_library.yaml --speeds 0.7,0.6 --work-dir results/lib3 --out-dir results/lib3/speeds --workers 1 --timeout 2300 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.70
description: walktune speed library entry for 0.70 m/s in joints
th_b: 82.58236428107823
states:
  1: {k_d1: 372.3130762769387, k_d2: 946.2510660019984, k_d3: 25.103230347121247, k_d4: 13.45348156405887,
    b_d1: 50.8203298974984, b_d2: 340.89586037832834, b_d3: 5, b_d4: 7.0246556246740335, th_l: 75.70369632601299,
    th_a: 0}
  2: {k_d1: 372.3130762769387, k_d2: 34.83784583190563, k_d3: 30, k_d4: 15.764850956126182, b_d1: 50.8203298974984,
    b_d2: 1, b_d3: 5, b_d4: 20.62211781738183, th_l: 114.18534966345763, th_a: 0}
  3: {k_d1: 372.3130762769387, k_d2: 90.72676063703294, k_d3: 0, k_d4: 5, b_d1: 50.8203298974984, b_d2: 1,
    b_d3: 1.9401595643838883, b_d4: 1, th_l: 122, th_a: 8.639778887406258}
  4: {k_d1: 372.3130762769387, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 50.8203298974984, b_d2: 0, b_d3: 5, b_d4: 1,
    th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.70
  trial: 45
  storage: results/lib3/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.7
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.6970516154454415, cot_positive: 0.17412609555648134, cot_elements: 0.20244279173818502,
          double_support: 0.1764769346702451, peak_torque: 283.0060103186978}
        fig5: {status: walking, speed: 0.6951761080484011, cot_positive: 0.1750309293878633, cot_elements: 0.203072475497925,
          double_support: 0.17625825988557242, peak_torque: 283.0899143974667}
        fig6: {status: walking, speed: 0.701421641961759, cot_positive: 0.17737826047271568, cot_elements: 0.21067193543719948,
          double_support: 0.2006645325591741, peak_torque: 282.14809805420157}
      walked: true
      speed: 0.697883121818534
      cot_positive: 0.17551176180568676
      cot_elements: 0.2053957342244365
      double_support: 0.18446657570499722
      peak_torque: 283.0899143974667
      floquet_max: 0.1975905929877603
      push_forward: 315.625
      push_backward: 121.875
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
      summary: 97/100 model-error draws walked (>= 90 needed)
      figures: {walked: 97, fell: 3, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --speeds 0.7,0.6 --work-dir results/lib3 --out-dir
      results/lib3/speeds --workers 1 --timeout 2300 --no-progress
