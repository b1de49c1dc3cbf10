# walktune speed library: 1.10 m/s in `joints`. Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 1.101, fig5 1.095, fig6 1.106;
# cot_positive 0.2417, cot_elements 0.2751, double support 0.09934 (means over the starts);
# floquet_max 0.09366; push margins (0.2 s at mid-stance) forward 706.2 N, backward 553.1 N;
# worst |torque| 371.7 N m.
# check starts: every start within +-0.03 m/s of 1.10
# check floquet_max: floquet_max 0.094 (<= 0.8 needed)
# check pushes: 6/6 pushes recovered
# check model_error: 98/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): accepted: every check passed and cot_positive 0.2444 -> 0.2417; as: walktune optimize --gains results/libtime/refined/v1.10.start.yaml --initial fig4 --actuation joints --speed 1.1 --speed-tol 0.02 --space results/libtime/refined/v1.10.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir results/libtime/speeds --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v1.10
description: walktune speed library entry for 1.10 m/s in joints
th_b: 80.78606304834462
states:
  1: {k_d1: 317.61030753680484, k_d2: 1057.5352707624468, k_d3: 35.75270498676332, k_d4: 15.258161677340091,
    b_d1: 62.04086084036674, b_d2: 245.2172539632417, b_d3: 5, b_d4: 5.85152749867603, th_l: 77.81843630289657,
    th_a: 0}
  2: {k_d1: 317.61030753680484, k_d2: 25.05558244368066, k_d3: 30, k_d4: 12.94714831249125, b_d1: 62.04086084036674,
    b_d2: 1, b_d3: 5, b_d4: 9.612490459531848, th_l: 108.98114542242855, th_a: 0}
  3: {k_d1: 317.61030753680484, k_d2: 91.22414730839822, k_d3: 0, k_d4: 5, b_d1: 62.04086084036674, b_d2: 1,
    b_d3: 1.8446562249028828, b_d4: 1, th_l: 122, th_a: 2.728550700735271}
  4: {k_d1: 317.61030753680484, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 62.04086084036674, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v1.10
  trial: 65
  storage: results/libtime/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 1.1
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 1.1013740292295522, cot_positive: 0.23506648994467122, cot_elements: 0.26722218216921606,
          double_support: 0.10245223360116337, peak_torque: 371.73802584425937}
        fig5: {status: walking, speed: 1.0948328716770972, cot_positive: 0.252140586692944, cot_elements: 0.28386237697220956,
          double_support: 0.08888793771471608, peak_torque: 371.7409753938806}
        fig6: {status: walking, speed: 1.1062632600395341, cot_positive: 0.2377561549084841, cot_elements: 0.27416953742794165,
          double_support: 0.10666605507645813, peak_torque: 371.7271785522163}
      walked: true
      speed: 1.1008233869820612
      cot_positive: 0.24165441051536643
      cot_elements: 0.27508469885645576
      double_support: 0.09933540879744585
      peak_torque: 371.7409753938806
      floquet_max: 0.09365703632232769
      push_forward: 706.25
      push_backward: 553.125
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 1.10
      figures: {}
    - name: floquet_max
      passed: true
      summary: floquet_max 0.094 (<= 0.8 needed)
      figures: {floquet_max: 0.09365703632232769, max: 0.8}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 98/100 model-error draws walked (>= 90 needed)
      figures: {walked: 98, fell: 2, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir
      results/libtime/speeds --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/libtime/refined/v1.10.start.yaml --initial fig4 --actuation
        joints --speed 1.1 --speed-tol 0.02 --space results/libtime/refined/v1.10.space.yaml --max-iter
        4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime
        --out-dir results/libtime/speeds --no-progress
      refiner:
        values: {k_d2@1: 1057.5352707624468, b_d2@1: 245.2172539632417, th_l@1: 77.81843630289657, k_d2@2: 25.05558244368066,
          th_l@2: 108.98114542242855, k_d2@3: 91.22414730839822, k_d3@1: 35.75270498676332, b_d3@3: 1.8446562249028828,
          k_d4@1: 15.258161677340091, k_d4@2: 12.94714831249125, b_d4@1: 5.85152749867603, b_d4@2: 9.612490459531848,
          th_a@3: 2.728550700735271, th_b: 80.78606304834462, k_d1: 317.61030753680484, b_d1: 62.04086084036674}
        summary: 'IPOPT Maximum_Iterations_Exceeded after 16 iterations; verified round 3, iterate 1:
          cot_positive 0.2351 at 1.1014 m/s (from fig4)'
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 16, seconds: 50.00019904199871,
          nlp_start_cot: 0.25385327520960943, nlp_cot: 0.2515650779801691, candidate: 'round 3, iterate
            1', floquet_max_nlp: 0.09367670835318555, cpu_seconds: 37.63803019900013, sim_cot_positive: 0.23505981714142374,
          sim_speed: 1.1013518643878326}
      accepted: true
      figures:
        per_start:
          fig4: {status: walking, speed: 1.1013740292295522, cot_positive: 0.23506648994467122, cot_elements: 0.26722218216921606,
            double_support: 0.10245223360116337, peak_torque: 371.73802584425937}
          fig5: {status: walking, speed: 1.0948328716770972, cot_positive: 0.252140586692944, cot_elements: 0.28386237697220956,
            double_support: 0.08888793771471608, peak_torque: 371.7409753938806}
          fig6: {status: walking, speed: 1.1062632600395341, cot_positive: 0.2377561549084841, cot_elements: 0.27416953742794165,
            double_support: 0.10666605507645813, peak_torque: 371.7271785522163}
        walked: true
        speed: 1.1008233869820612
        cot_positive: 0.24165441051536643
        cot_elements: 0.27508469885645576
        double_support: 0.09933540879744585
        peak_torque: 371.7409753938806
        floquet_max: 0.09365703632232769
        push_forward: 706.25
        push_backward: 553.125
      checks:
      - name: cost
        passed: true
        summary: cot_positive 0.2417 against the entry's 0.2444 (must be lower)
        figures: {cot: 0.24165441051536643, entry: 0.24443730595265556}
      - name: starts
        passed: true
        summary: every start within +-0.03 m/s of 1.10
        figures: {}
      - name: floquet_max
        passed: true
        summary: floquet_max 0.094 (<= 0.8 needed)
        figures: {floquet_max: 0.09365703632232769, max: 0.8}
      - name: pushes
        passed: true
        summary: 6/6 pushes recovered
        figures: {recovered: 6, total: 6}
      - name: model_error
        passed: true
        summary: 98/100 model-error draws walked (>= 90 needed)
        figures: {walked: 98, fell: 2, run: 100, draws: 100, sigma: 0.1, seed: 0}
      reason: 'accepted: every check passed and cot_positive 0.2444 -> 0.2417'
