# walktune speed library: 0.70 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.6872, fig5 0.6859, fig6 0.69;
# cot_positive 0.1699, cot_elements 0.2067, double support 0.1842 (means over the starts);
# floquet_max 0.1706; push margins (0.2 s at mid-stance) forward 325 N, backward 78.12 N;
# worst |torque| 285.5 N m.
# check starts: every start within +-0.03 m/s of 0.70
# check floquet_max: floquet_max 0.171 (<= 0.8 needed)
# check pushes: 6/6 pushes recovered
# check model_error: 97/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): accepted: every check passed and cot_positive 0.1755 -> 0.1699; as: walktune optimize --gains results/lib3/refined/v0.70.start.yaml --initial fig4 --actuation joints --speed 0.7 --speed-tol 0.02 --space results/lib3/refined/v0.70.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --speeds 0.7,0.6 --work-dir results/lib3 --out-dir results/lib3/speeds --workers 1 --timeout 2300 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.70
description: walktune speed library entry for 0.70 m/s in joints
th_b: 83.05923294032216
states:
  1: {k_d1: 386.6429823129818, k_d2: 980.8272672625347, k_d3: 25.103230347334357, k_d4: 10.763703257301938,
    b_d1: 52.78048238264727, b_d2: 338.26326296110364, b_d3: 5, b_d4: 6.50301655611802, th_l: 76.53367134246436,
    th_a: 0}
  2: {k_d1: 386.6429823129818, k_d2: 41.80537264704626, k_d3: 30, k_d4: 18.916799098406575, b_d1: 52.78048238264727,
    b_d2: 1, b_d3: 5, b_d4: 20.905688610226406, th_l: 117.1763042219785, th_a: 0}
  3: {k_d1: 386.6429823129818, k_d2: 89.98283940927888, k_d3: 0, k_d4: 5, b_d1: 52.78048238264727, b_d2: 1,
    b_d3: 1.90903250819821, b_d4: 1, th_l: 122, th_a: 7.932776581465375}
  4: {k_d1: 386.6429823129818, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 52.78048238264727, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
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
        fig4: {status: walking, speed: 0.6871715542171455, cot_positive: 0.16948179884094472, cot_elements: 0.20562533971191127,
          double_support: 0.18098638563954808, peak_torque: 285.0935220057763}
        fig5: {status: walking, speed: 0.6859357284018881, cot_positive: 0.17024156626283862, cot_elements: 0.20612907437301464,
          double_support: 0.18097677222574937, peak_torque: 285.14205086633996}
        fig6: {status: walking, speed: 0.6900426062553352, cot_positive: 0.1700000549658952, cot_elements: 0.20832372259548523,
          double_support: 0.19060917474285652, peak_torque: 285.5463059592461}
      walked: true
      speed: 0.6877166296247896
      cot_positive: 0.16990780668989283
      cot_elements: 0.20669271222680372
      double_support: 0.18419077753605131
      peak_torque: 285.5463059592461
      floquet_max: 0.17058313746934942
      push_forward: 325.0
      push_backward: 78.125
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 0.70
      figures: {}
    - name: floquet_max
      passed: true
      summary: floquet_max 0.171 (<= 0.8 needed)
      figures: {floquet_max: 0.17058313746934942, max: 0.8}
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
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/lib3/refined/v0.70.start.yaml --initial fig4 --actuation
        joints --speed 0.7 --speed-tol 0.02 --space results/lib3/refined/v0.70.space.yaml --max-iter 4
        --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --speeds 0.6,0.7,0.8,0.9,1.0,1.1,1.2
        --work-dir results/lib3 --workers 1 --no-progress
      refiner:
        values: {k_d2@1: 980.8272672625347, b_d2@1: 338.26326296110364, th_l@1: 76.53367134246436, k_d2@2: 41.80537264704626,
          th_l@2: 117.1763042219785, k_d2@3: 89.98283940927888, k_d3@1: 25.103230347334357, b_d3@3: 1.90903250819821,
          k_d4@1: 10.763703257301938, k_d4@2: 18.916799098406575, b_d4@1: 6.50301655611802, b_d4@2: 20.905688610226406,
          th_a@3: 7.932776581465375, th_b: 83.05923294032216, k_d1: 386.6429823129818, b_d1: 52.78048238264727}
        summary: 'IPOPT Maximum_Iterations_Exceeded after 32 iterations; verified round 8, iterate 2:
          cot_positive 0.1697 at 0.6871 m/s (from fig4)'
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 32, seconds: 137.66038323599787,
          nlp_start_cot: 0.18081987448664824, nlp_cot: 0.17492642054203664, candidate: 'round 8, iterate
            2', floquet_max_nlp: 0.17018729499422772, cpu_seconds: 96.9037330050001, sim_cot_positive: 0.16968368236436326,
          sim_speed: 0.6871126993072644}
      accepted: true
      figures:
        per_start:
          fig4: {status: walking, speed: 0.6871715542171455, cot_positive: 0.16948179884094472, cot_elements: 0.20562533971191127,
            double_support: 0.18098638563954808, peak_torque: 285.0935220057763}
          fig5: {status: walking, speed: 0.6859357284018881, cot_positive: 0.17024156626283862, cot_elements: 0.20612907437301464,
            double_support: 0.18097677222574937, peak_torque: 285.14205086633996}
          fig6: {status: walking, speed: 0.6900426062553352, cot_positive: 0.1700000549658952, cot_elements: 0.20832372259548523,
            double_support: 0.19060917474285652, peak_torque: 285.5463059592461}
        walked: true
        speed: 0.6877166296247896
        cot_positive: 0.16990780668989283
        cot_elements: 0.20669271222680372
        double_support: 0.18419077753605131
        peak_torque: 285.5463059592461
        floquet_max: 0.17058313746934942
        push_forward: 325.0
        push_backward: 78.125
      checks:
      - name: cost
        passed: true
        summary: cot_positive 0.1699 against the entry's 0.1755 (must be lower)
        figures: {cot: 0.16990780668989283, entry: 0.17551176180568676}
      - name: starts
        passed: true
        summary: every start within +-0.03 m/s of 0.70
        figures: {}
      - name: floquet_max
        passed: true
        summary: floquet_max 0.171 (<= 0.8 needed)
        figures: {floquet_max: 0.17058313746934942, max: 0.8}
      - name: pushes
        passed: true
        summary: 6/6 pushes recovered
        figures: {recovered: 6, total: 6}
      - name: model_error
        passed: true
        summary: 97/100 model-error draws walked (>= 90 needed)
        figures: {walked: 97, fell: 3, run: 100, draws: 100, sigma: 0.1, seed: 0}
      reason: 'accepted: every check passed and cot_positive 0.1755 -> 0.1699'
