# walktune speed library: 0.80 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.7939, fig5 0.7947, fig6 0.7886;
# cot_positive 0.2118, cot_elements 0.2243, double support 0.1981 (means over the starts);
# floquet_max 0.03557; push margins (0.2 s at mid-stance) forward 500 N, backward 450 N;
# worst |torque| 193.1 N m.
# check starts: every start within +-0.03 m/s of 0.80
# check pushes: 6/6 pushes recovered
# check model_error: 91/100 model-error draws walked (>= 90 needed)
# made by: walktune library studies/speed_library.yaml --workers 2 --timeout 1680 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.80
description: walktune speed library entry for 0.80 m/s in joints
th_b: 81.39250412740718
states:
  1: {k_d1: 283.66015100384055, k_d2: 753.7308413914733, k_d3: 47.833720926751575, k_d4: 6.044723675391894,
    b_d1: 62.37838294172247, b_d2: 198.53862481648582, b_d3: 5, b_d4: 15, th_l: 77.90224396787792, th_a: 0}
  2: {k_d1: 283.66015100384055, k_d2: 30.539807599773347, k_d3: 30, k_d4: 12.456000276132345, b_d1: 62.37838294172247,
    b_d2: 1, b_d3: 5, b_d4: 15, th_l: 110.57983675831724, th_a: 0}
  3: {k_d1: 283.66015100384055, k_d2: 77.37380513517004, k_d3: 0, k_d4: 5, b_d1: 62.37838294172247, b_d2: 1,
    b_d3: 1.2037582093622032, b_d4: 1, th_l: 122, th_a: 4.481420544009509}
  4: {k_d1: 283.66015100384055, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 62.37838294172247, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.80
  trial: 55
  storage: results/library/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.8
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.7939455621353663, cot_positive: 0.2111076559239023, cot_elements: 0.22486046813843663,
          double_support: 0.2028769269760119, peak_torque: 193.12120938727386}
        fig5: {status: walking, speed: 0.7947313975728374, cot_positive: 0.21046892039475468, cot_elements: 0.2237459749082959,
          double_support: 0.2028587619227588, peak_torque: 193.01385234557208}
        fig6: {status: walking, speed: 0.7886429765127803, cot_positive: 0.2138418243089541, cot_elements: 0.2244179769524892,
          double_support: 0.1885017193018324, peak_torque: 193.0140667161443}
      walked: true
      speed: 0.7924399787403279
      cot_positive: 0.21180613354253705
      cot_elements: 0.2243414733330739
      double_support: 0.1980791360668677
      peak_torque: 193.12120938727386
      floquet_max: 0.035565021212634516
      push_forward: 500.0
      push_backward: 450.0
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
      summary: 91/100 model-error draws walked (>= 90 needed)
      figures: {walked: 91, fell: 9, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --workers 2 --timeout 1680 --no-progress
