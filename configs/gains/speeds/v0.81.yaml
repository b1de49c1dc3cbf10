# walktune speed library: 0.81 m/s in `joints`. Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.8007, fig5 0.7998, fig6 0.7997;
# cot_positive 0.1772, cot_elements 0.2078, double support 0.1455 (means over the starts);
# floquet_max 0.0391; push margins (0.2 s at mid-stance) forward 543.8 N, backward 412.5 N;
# worst |torque| 281.8 N m.
# check starts: every start within +-0.03 m/s of 0.81
# check floquet_max: floquet_max 0.039 (<= 0.8 needed)
# check push_margin: push margins 544 / 412 N (forward / backward; >= 370 N needed)
# check pushes: 6/6 pushes recovered
# check model_error: 91/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): accepted: every check passed and cot_positive 0.1795 -> 0.1772; as: walktune optimize --gains results/libtime/refined/v0.81.start.yaml --initial fig4 --actuation joints --speed 0.81 --speed-tol 0.02 --space results/libtime/refined/v0.81.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir results/libtime/speeds --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.81
description: walktune speed library entry for 0.81 m/s in joints
th_b: 82.8837910340499
states:
  1: {k_d1: 375.2731285540967, k_d2: 906.538510445859, k_d3: 27.62945229895274, k_d4: 9.015509263090236,
    b_d1: 46.56500222384962, b_d2: 325.1324383288058, b_d3: 5, b_d4: 6.920307199216973, th_l: 73.25702437986263,
    th_a: 0}
  2: {k_d1: 375.2731285540967, k_d2: 35.852771099795184, k_d3: 30, k_d4: 13.985139617255376, b_d1: 46.56500222384962,
    b_d2: 1, b_d3: 5, b_d4: 12.931365158703244, th_l: 108.50169938847169, th_a: 0}
  3: {k_d1: 375.2731285540967, k_d2: 66.22471805942155, k_d3: 0, k_d4: 5, b_d1: 46.56500222384962, b_d2: 1,
    b_d3: 1.2077884637158507, b_d4: 1, th_l: 122, th_a: 6.397630931858644}
  4: {k_d1: 375.2731285540967, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 46.56500222384962, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.81
  trial: 45
  storage: results/libtime/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.81
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.8006806280215472, cot_positive: 0.17934518810450048, cot_elements: 0.2104175020956839,
          double_support: 0.14546820260031926, peak_torque: 281.77752325473926}
        fig5: {status: walking, speed: 0.7997655884941907, cot_positive: 0.1674048229237747, cot_elements: 0.19632274492404617,
          double_support: 0.14546846433865496, peak_torque: 281.7671166372248}
        fig6: {status: walking, speed: 0.7996857608878695, cot_positive: 0.1847901771375137, cot_elements: 0.2165922108737916,
          double_support: 0.145469249287366, peak_torque: 281.76572293476926}
      walked: true
      speed: 0.8000439924678692
      cot_positive: 0.17718006272192963
      cot_elements: 0.20777748596450726
      double_support: 0.1454686387421134
      peak_torque: 281.77752325473926
      floquet_max: 0.039099752993805234
      push_forward: 543.75
      push_backward: 412.5
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 0.81
      figures: {}
    - name: floquet_max
      passed: true
      summary: floquet_max 0.039 (<= 0.8 needed)
      figures: {floquet_max: 0.039099752993805234, max: 0.8}
    - name: push_margin
      passed: true
      summary: push margins 544 / 412 N (forward / backward; >= 370 N needed)
      figures: {forward: 543.75, backward: 412.5, min: 370.0}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 91/100 model-error draws walked (>= 90 needed)
      figures: {walked: 91, fell: 9, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir
      results/libtime/speeds --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/libtime/refined/v0.81.start.yaml --initial fig4 --actuation
        joints --speed 0.81 --speed-tol 0.02 --space results/libtime/refined/v0.81.space.yaml --max-iter
        4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime
        --out-dir results/libtime/speeds --no-progress
      refiner:
        values: {k_d2@1: 906.538510445859, b_d2@1: 325.1324383288058, th_l@1: 73.25702437986263, k_d2@2: 35.852771099795184,
          th_l@2: 108.50169938847169, k_d2@3: 66.22471805942155, k_d3@1: 27.62945229895274, b_d3@3: 1.2077884637158507,
          k_d4@1: 9.015509263090236, k_d4@2: 13.985139617255376, b_d4@1: 6.920307199216973, b_d4@2: 12.931365158703244,
          th_a@3: 6.397630931858644, th_b: 82.8837910340499, k_d1: 375.2731285540967, b_d1: 46.56500222384962}
        summary: 'IPOPT Maximum_Iterations_Exceeded after 8 iterations; verified round 1, iterate 2: cot_positive
          0.1793 at 0.8007 m/s (from fig4)'
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 8, seconds: 44.32358562599984, nlp_start_cot: 0.17494432356482661,
          nlp_cot: 0.17427292210981965, candidate: 'round 1, iterate 2', floquet_max_nlp: 0.03935529343054186,
          cpu_seconds: 32.631920392, sim_cot_positive: 0.179324281738242, sim_speed: 0.8006863378105992}
      accepted: true
      figures:
        per_start:
          fig4: {status: walking, speed: 0.8006806280215472, cot_positive: 0.17934518810450048, cot_elements: 0.2104175020956839,
            double_support: 0.14546820260031926, peak_torque: 281.77752325473926}
          fig5: {status: walking, speed: 0.7997655884941907, cot_positive: 0.1674048229237747, cot_elements: 0.19632274492404617,
            double_support: 0.14546846433865496, peak_torque: 281.7671166372248}
          fig6: {status: walking, speed: 0.7996857608878695, cot_positive: 0.1847901771375137, cot_elements: 0.2165922108737916,
            double_support: 0.145469249287366, peak_torque: 281.76572293476926}
        walked: true
        speed: 0.8000439924678692
        cot_positive: 0.17718006272192963
        cot_elements: 0.20777748596450726
        double_support: 0.1454686387421134
        peak_torque: 281.77752325473926
        floquet_max: 0.039099752993805234
        push_forward: 543.75
        push_backward: 412.5
      checks:
      - name: cost
        passed: true
        summary: cot_positive 0.1772 against the entry's 0.1795 (must be lower)
        figures: {cot: 0.17718006272192963, entry: 0.17952598792145605}
      - name: starts
        passed: true
        summary: every start within +-0.03 m/s of 0.81
        figures: {}
      - name: floquet_max
        passed: true
        summary: floquet_max 0.039 (<= 0.8 needed)
        figures: {floquet_max: 0.039099752993805234, max: 0.8}
      - name: push_margin
        passed: true
        summary: push margins 544 / 412 N (forward / backward; >= 370 N needed)
        figures: {forward: 543.75, backward: 412.5, min: 370.0}
      - name: pushes
        passed: true
        summary: 6/6 pushes recovered
        figures: {recovered: 6, total: 6}
      - name: model_error
        passed: true
        summary: 91/100 model-error draws walked (>= 90 needed)
        figures: {walked: 91, fell: 9, run: 100, draws: 100, sigma: 0.1, seed: 0}
      reason: 'accepted: every check passed and cot_positive 0.1795 -> 0.1772'
