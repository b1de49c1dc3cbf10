# walktune speed library: 0.70 m/s in `joints`. Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.6962, fig5 0.6969, fig6 0.6958;
# cot_positive 0.1687, cot_elements 0.1825, double support 0.1511 (means over the starts);
# floquet_max 0.01664; push margins (0.2 s at mid-stance) forward 618.8 N, backward 284.4 N;
# worst |torque| 290.4 N m.
# check starts: every start within +-0.03 m/s of 0.70
# check floquet_max: floquet_max 0.017 (<= 0.8 needed)
# check pushes: 6/6 pushes recovered
# check model_error: 93/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): accepted: every check passed and cot_positive 0.1704 -> 0.1687; as: walktune optimize --gains results/libtime/refined/v0.70.start.yaml --initial fig4 --actuation joints --speed 0.7 --speed-tol 0.02 --space results/libtime/refined/v0.70.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir results/libtime/speeds --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.70
description: walktune speed library entry for 0.70 m/s in joints
th_b: 83.77899901238922
states:
  1: {k_d1: 392.27973080217595, k_d2: 1011.3859085858497, k_d3: 24.819061218175197, k_d4: 6.5918856454331936,
    b_d1: 68.12895924169096, b_d2: 380.24443746598456, b_d3: 5, b_d4: 10.328490436596075, th_l: 75.43208360598743,
    th_a: 0}
  2: {k_d1: 392.27973080217595, k_d2: 33.47732551450237, k_d3: 30, k_d4: 11.01486603786264, b_d1: 68.12895924169096,
    b_d2: 1, b_d3: 5, b_d4: 10.397058352682285, th_l: 105.0000113518995, th_a: 0}
  3: {k_d1: 392.27973080217595, k_d2: 57.745815256304304, k_d3: 0, k_d4: 5, b_d1: 68.12895924169096, b_d2: 1,
    b_d3: 1.1869204470789825, b_d4: 1, th_l: 122, th_a: 8.544928942776995}
  4: {k_d1: 392.27973080217595, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 68.12895924169096, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.70
  trial: 55
  storage: results/libtime/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.7
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.6961666855653216, cot_positive: 0.16877511052841837, cot_elements: 0.18247758766219244,
          double_support: 0.15110612527555106, peak_torque: 290.3914426236899}
        fig5: {status: walking, speed: 0.6969416094086448, cot_positive: 0.16862747631539665, cot_elements: 0.1825471818168716,
          double_support: 0.15110604830218027, peak_torque: 290.39074567723424}
        fig6: {status: walking, speed: 0.6957887865401575, cot_positive: 0.16864845786133392, cot_elements: 0.18250652165388373,
          double_support: 0.15110618003786147, peak_torque: 290.3929116066868}
      walked: true
      speed: 0.6962990271713746
      cot_positive: 0.16868368156838298
      cot_elements: 0.18251043037764925
      double_support: 0.15110611787186426
      peak_torque: 290.3929116066868
      floquet_max: 0.016643041846922436
      push_forward: 618.75
      push_backward: 284.375
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 0.70
      figures: {}
    - name: floquet_max
      passed: true
      summary: floquet_max 0.017 (<= 0.8 needed)
      figures: {floquet_max: 0.016643041846922436, max: 0.8}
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
      command: walktune optimize --gains results/libtime/refined/v0.70.start.yaml --initial fig4 --actuation
        joints --speed 0.7 --speed-tol 0.02 --space results/libtime/refined/v0.70.space.yaml --max-iter
        4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime
        --out-dir results/libtime/speeds --no-progress
      refiner:
        values: {k_d2@1: 1011.3859085858497, b_d2@1: 380.24443746598456, th_l@1: 75.43208360598743, k_d2@2: 33.47732551450237,
          th_l@2: 105.0000113518995, k_d2@3: 57.745815256304304, k_d3@1: 24.819061218175197, b_d3@3: 1.1869204470789825,
          k_d4@1: 6.5918856454331936, k_d4@2: 11.01486603786264, b_d4@1: 10.328490436596075, b_d4@2: 10.397058352682285,
          th_a@3: 8.544928942776995, th_b: 83.77899901238922, k_d1: 392.27973080217595, b_d1: 68.12895924169096}
        summary: 'IPOPT Maximum_Iterations_Exceeded after 12 iterations; verified round 2, iterate 1:
          cot_positive 0.1689 at 0.6963 m/s (from fig4)'
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 12, seconds: 40.378159217005305,
          nlp_start_cot: 0.1727578238164604, nlp_cot: 0.17097493533186434, candidate: 'round 2, iterate
            1', floquet_max_nlp: 0.014975291731707445, cpu_seconds: 29.011984229999996, sim_cot_positive: 0.16888878268397617,
          sim_speed: 0.6962658452916437}
      accepted: true
      figures:
        per_start:
          fig4: {status: walking, speed: 0.6961666855653216, cot_positive: 0.16877511052841837, cot_elements: 0.18247758766219244,
            double_support: 0.15110612527555106, peak_torque: 290.3914426236899}
          fig5: {status: walking, speed: 0.6969416094086448, cot_positive: 0.16862747631539665, cot_elements: 0.1825471818168716,
            double_support: 0.15110604830218027, peak_torque: 290.39074567723424}
          fig6: {status: walking, speed: 0.6957887865401575, cot_positive: 0.16864845786133392, cot_elements: 0.18250652165388373,
            double_support: 0.15110618003786147, peak_torque: 290.3929116066868}
        walked: true
        speed: 0.6962990271713746
        cot_positive: 0.16868368156838298
        cot_elements: 0.18251043037764925
        double_support: 0.15110611787186426
        peak_torque: 290.3929116066868
        floquet_max: 0.016643041846922436
        push_forward: 618.75
        push_backward: 284.375
      checks:
      - name: cost
        passed: true
        summary: cot_positive 0.1687 against the entry's 0.1704 (must be lower)
        figures: {cot: 0.16868368156838298, entry: 0.1703921779651039}
      - name: starts
        passed: true
        summary: every start within +-0.03 m/s of 0.70
        figures: {}
      - name: floquet_max
        passed: true
        summary: floquet_max 0.017 (<= 0.8 needed)
        figures: {floquet_max: 0.016643041846922436, max: 0.8}
      - name: pushes
        passed: true
        summary: 6/6 pushes recovered
        figures: {recovered: 6, total: 6}
      - name: model_error
        passed: true
        summary: 93/100 model-error draws walked (>= 90 needed)
        figures: {walked: 93, fell: 7, run: 100, draws: 100, sigma: 0.1, seed: 0}
      reason: 'accepted: every check passed and cot_positive 0.1704 -> 0.1687'
