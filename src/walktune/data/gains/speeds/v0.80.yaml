# walktune speed library: 0.80 m/s in `joints`. Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.7868, fig5 0.7849, fig6 0.7891;
# cot_positive 0.1818, cot_elements 0.2204, double support 0.1705 (means over the starts);
# floquet_max 0.09002; push margins (0.2 s at mid-stance) forward 509.4 N, backward 450 N;
# worst |torque| 283.8 N m.
# check starts: every start within +-0.03 m/s of 0.80
# check pushes: 6/6 pushes recovered
# check model_error: 94/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): not refined: the optimiser verified nothing (IPOPT Maximum_Iterations_Exceeded after 4 iterations; nothing verified (no candidate simulated)); as: walktune optimize --gains results/libtime/refined/v0.80.start.yaml --initial fig4 --actuation joints --speed 0.8 --speed-tol 0.02 --space results/libtime/refined/v0.80.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir results/libtime/speeds --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.80
description: walktune speed library entry for 0.80 m/s in joints
th_b: 83.42017854295285
states:
  1: {k_d1: 367.2832372223373, k_d2: 883.1871963360331, k_d3: 26.77597102287522, k_d4: 6.748045882513583,
    b_d1: 53.30071296250763, b_d2: 320.79881492567444, b_d3: 5, b_d4: 6.614541215517876, th_l: 72.87552444543762,
    th_a: 0}
  2: {k_d1: 367.2832372223373, k_d2: 38.49982476762997, k_d3: 30, k_d4: 12.97340708815309, b_d1: 53.30071296250763,
    b_d2: 1, b_d3: 5, b_d4: 11.076282993311324, th_l: 107.43597946578251, th_a: 0}
  3: {k_d1: 367.2832372223373, k_d2: 81.8927686436091, k_d3: 0, k_d4: 5, b_d1: 53.30071296250763, b_d2: 1,
    b_d3: 1.6644673633541225, b_d4: 1, th_l: 122, th_a: 5.672846548645306}
  4: {k_d1: 367.2832372223373, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 53.30071296250763, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.80
  trial: 33
  storage: results/libtime/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.8
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.7868336985142323, cot_positive: 0.18088551916995857, cot_elements: 0.21846012439579543,
          double_support: 0.16524550241346123, peak_torque: 283.8494110787252}
        fig5: {status: walking, speed: 0.7848547997348045, cot_positive: 0.18161560304262123, cot_elements: 0.21908639902131807,
          double_support: 0.16523321847637734, peak_torque: 283.8404729808182}
        fig6: {status: walking, speed: 0.7890623295348766, cot_positive: 0.18303471076679131, cot_elements: 0.22361419903939103,
          double_support: 0.1809807391077692, peak_torque: 283.83552903520894}
      walked: true
      speed: 0.786916942594638
      cot_positive: 0.1818452776597904
      cot_elements: 0.22038690748550152
      double_support: 0.17048648666586927
      peak_torque: 283.8494110787252
      floquet_max: 0.09002370880370442
      push_forward: 509.375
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
      summary: 94/100 model-error draws walked (>= 90 needed)
      figures: {walked: 94, fell: 6, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir
      results/libtime/speeds --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/libtime/refined/v0.80.start.yaml --initial fig4 --actuation
        joints --speed 0.8 --speed-tol 0.02 --space results/libtime/refined/v0.80.space.yaml --max-iter
        4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime
        --out-dir results/libtime/speeds --no-progress
      refiner:
        values: null
        summary: IPOPT Maximum_Iterations_Exceeded after 4 iterations; nothing verified (no candidate
          simulated)
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 4, seconds: 25.807514004998666,
          nlp_start_cot: 0.18238079419707964, nlp_cot: 0.1814208020796378, candidate: '', floquet_max_nlp: .nan,
          cpu_seconds: 15.513011583999997}
      accepted: false
      figures: null
      checks: []
      reason: 'not refined: the optimiser verified nothing (IPOPT Maximum_Iterations_Exceeded after 4
        iterations; nothing verified (no candidate simulated))'
