# walktune speed library: 1.00 m/s in `joints`. Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.9873, fig5 0.987, fig6 0.987;
# cot_positive 0.221, cot_elements 0.2543, double support 0.1193 (means over the starts);
# floquet_max 0.09632; push margins (0.2 s at mid-stance) forward 468.8 N, backward 487.5 N;
# worst |torque| 268.7 N m.
# check starts: every start within +-0.03 m/s of 1.00
# check pushes: 6/6 pushes recovered
# check model_error: 93/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): not refined: the optimiser verified nothing (IPOPT Maximum_Iterations_Exceeded after 4 iterations; nothing verified (no candidate simulated)); as: walktune optimize --gains results/libtime/refined/v1.00.start.yaml --initial fig4 --actuation joints --speed 1 --speed-tol 0.02 --space results/libtime/refined/v1.00.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir results/libtime/speeds --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v1.00
description: walktune speed library entry for 1.00 m/s in joints
th_b: 82.10596686583963
states:
  1: {k_d1: 355.1211711397448, k_d2: 961.162451298148, k_d3: 33.2870341422099, k_d4: 12.497344290193976,
    b_d1: 62.001052733186185, b_d2: 240.57579450775438, b_d3: 5, b_d4: 5.880009596727533, th_l: 76.69309134089082,
    th_a: 0}
  2: {k_d1: 355.1211711397448, k_d2: 36.75116791900417, k_d3: 30, k_d4: 13.844666878599048, b_d1: 62.001052733186185,
    b_d2: 1, b_d3: 5, b_d4: 9.889594783938103, th_l: 105.07170776676296, th_a: 0}
  3: {k_d1: 355.1211711397448, k_d2: 106.69922054955002, k_d3: 0, k_d4: 5, b_d1: 62.001052733186185, b_d2: 1,
    b_d3: 1.8251666224205878, b_d4: 1, th_l: 122, th_a: 7.505639236111418}
  4: {k_d1: 355.1211711397448, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 62.001052733186185, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v1.00
  trial: 63
  storage: results/libtime/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 1.0
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.9872540917860201, cot_positive: 0.221071235461617, cot_elements: 0.25446572178356247,
          double_support: 0.119264804549662, peak_torque: 268.72518321709833}
        fig5: {status: walking, speed: 0.9869647482756994, cot_positive: 0.22106321080402402, cot_elements: 0.2550514276819379,
          double_support: 0.11926546586823594, peak_torque: 268.73441060080614}
        fig6: {status: walking, speed: 0.986951900120639, cot_positive: 0.22072047166896988, cot_elements: 0.2534222833097646,
          double_support: 0.11926631743068458, peak_torque: 268.747173715398}
      walked: true
      speed: 0.9870569133941194
      cot_positive: 0.22095163931153697
      cot_elements: 0.25431314425842166
      double_support: 0.11926552928286083
      peak_torque: 268.747173715398
      floquet_max: 0.09632348528452735
      push_forward: 468.75
      push_backward: 487.5
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 1.00
      figures: {}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 93/100 model-error draws walked (>= 90 needed)
      figures: {walked: 93, fell: 7, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir
      results/libtime/speeds --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/libtime/refined/v1.00.start.yaml --initial fig4 --actuation
        joints --speed 1 --speed-tol 0.02 --space results/libtime/refined/v1.00.space.yaml --max-iter
        4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime
        --out-dir results/libtime/speeds --no-progress
      refiner:
        values: null
        summary: IPOPT Maximum_Iterations_Exceeded after 4 iterations; nothing verified (no candidate
          simulated)
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 4, seconds: 11.72923309700127, nlp_start_cot: 0.2269590789751129,
          nlp_cot: 0.21982727538167682, candidate: '', floquet_max_nlp: .nan, cpu_seconds: 8.263974785000016}
      accepted: false
      figures: null
      checks: []
      reason: 'not refined: the optimiser verified nothing (IPOPT Maximum_Iterations_Exceeded after 4
        iterations; nothing verified (no candidate simulated))'
