# walktune speed library: 0.80 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.7799, fig5 0.7759, fig6 0.782;
# cot_positive 0.1933, cot_elements 0.2178, double support 0.1781 (means over the starts);
# floquet_max 0.1415; push margins (0.2 s at mid-stance) forward 378.1 N, backward 246.9 N;
# worst |torque| 256.8 N m.
# check starts: every start within +-0.03 m/s of 0.80
# check floquet_max: floquet_max 0.141 (<= 0.8 needed)
# check pushes: 6/6 pushes recovered
# check model_error: 97/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): accepted: every check passed and cot_positive 0.1936 -> 0.1933; as: walktune optimize --gains results/lib3/refined/v0.80.start.yaml --initial fig4 --actuation joints --speed 0.8 --speed-tol 0.02 --space results/lib3/refined/v0.80.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --work-dir results/lib3 --out-dir results/lib3/speeds --workers 2 --timeout 4300 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.80
description: walktune speed library entry for 0.80 m/s in joints
th_b: 81.05074572675957
states:
  1: {k_d1: 350.1002632519423, k_d2: 903.038987579715, k_d3: 25.60703555904913, k_d4: 11.645817473432775,
    b_d1: 41.7017928880635, b_d2: 299.87348254855794, b_d3: 5, b_d4: 7.487433076344537, th_l: 75.34619038212028,
    th_a: 0}
  2: {k_d1: 350.1002632519423, k_d2: 35.65704233528821, k_d3: 30, k_d4: 13.897985724397026, b_d1: 41.7017928880635,
    b_d2: 1, b_d3: 5, b_d4: 17.10177282354642, th_l: 113.04726344407962, th_a: 0}
  3: {k_d1: 350.1002632519423, k_d2: 83.72457113903131, k_d3: 0, k_d4: 5, b_d1: 41.7017928880635, b_d2: 1,
    b_d3: 2.1293607544266955, b_d4: 1, th_l: 122, th_a: 6.779993630055401}
  4: {k_d1: 350.1002632519423, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 41.7017928880635, b_d2: 0, b_d3: 5, b_d4: 1,
    th_l: null, th_a: 0}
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
        fig4: {status: walking, speed: 0.7798651734729687, cot_positive: 0.18974063028925725, cot_elements: 0.21365085802989933,
          double_support: 0.17745395674241013, peak_torque: 256.62197854339763}
        fig5: {status: walking, speed: 0.7758811909911281, cot_positive: 0.18842873684976189, cot_elements: 0.2092082512075636,
          double_support: 0.16222392280601045, peak_torque: 256.64257157475936}
        fig6: {status: walking, speed: 0.7820050587360882, cot_positive: 0.20172200754720826, cot_elements: 0.23068122278776534,
          double_support: 0.19458048111433168, peak_torque: 256.8175758661471}
      walked: true
      speed: 0.7792504744000617
      cot_positive: 0.19329712489540915
      cot_elements: 0.21784677734174276
      double_support: 0.1780861202209174
      peak_torque: 256.8175758661471
      floquet_max: 0.1414845102888704
      push_forward: 378.125
      push_backward: 246.875
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 0.80
      figures: {}
    - name: floquet_max
      passed: true
      summary: floquet_max 0.141 (<= 0.8 needed)
      figures: {floquet_max: 0.1414845102888704, max: 0.8}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 97/100 model-error draws walked (>= 90 needed)
      figures: {walked: 97, fell: 3, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --work-dir results/lib3 --out-dir results/lib3/speeds
      --workers 2 --timeout 4300 --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/lib3/refined/v0.80.start.yaml --initial fig4 --actuation
        joints --speed 0.8 --speed-tol 0.02 --space results/lib3/refined/v0.80.space.yaml --max-iter 4
        --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --speeds 0.6,0.7,0.8,0.9,1.0,1.1,1.2
        --work-dir results/lib3 --workers 1 --no-progress
      refiner:
        values: {k_d2@1: 903.038987579715, b_d2@1: 299.87348254855794, th_l@1: 75.34619038212028, k_d2@2: 35.65704233528821,
          th_l@2: 113.04726344407962, k_d2@3: 83.72457113903131, k_d3@1: 25.60703555904913, b_d3@3: 2.1293607544266955,
          k_d4@1: 11.645817473432775, k_d4@2: 13.897985724397026, b_d4@1: 7.487433076344537, b_d4@2: 17.10177282354642,
          th_a@3: 6.779993630055401, th_b: 81.05074572675957, k_d1: 350.1002632519423, b_d1: 41.7017928880635}
        summary: 'IPOPT Maximum_Iterations_Exceeded after 24 iterations; verified round 5, iterate 1:
          cot_positive 0.1897 at 0.7797 m/s (from fig4)'
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 24, seconds: 128.2717710989964,
          nlp_start_cot: 0.19692454682030838, nlp_cot: 0.1968139709924831, candidate: 'round 5, iterate
            1', floquet_max_nlp: 0.14148249446870048, cpu_seconds: 88.30462592, sim_cot_positive: 0.18967007664120053,
          sim_speed: 0.779666015596019}
      accepted: true
      figures:
        per_start:
          fig4: {status: walking, speed: 0.7798651734729687, cot_positive: 0.18974063028925725, cot_elements: 0.21365085802989933,
            double_support: 0.17745395674241013, peak_torque: 256.62197854339763}
          fig5: {status: walking, speed: 0.7758811909911281, cot_positive: 0.18842873684976189, cot_elements: 0.2092082512075636,
            double_support: 0.16222392280601045, peak_torque: 256.64257157475936}
          fig6: {status: walking, speed: 0.7820050587360882, cot_positive: 0.20172200754720826, cot_elements: 0.23068122278776534,
            double_support: 0.19458048111433168, peak_torque: 256.8175758661471}
        walked: true
        speed: 0.7792504744000617
        cot_positive: 0.19329712489540915
        cot_elements: 0.21784677734174276
        double_support: 0.1780861202209174
        peak_torque: 256.8175758661471
        floquet_max: 0.1414845102888704
        push_forward: 378.125
        push_backward: 246.875
      checks:
      - name: cost
        passed: true
        summary: cot_positive 0.1933 against the entry's 0.1936 (must be lower)
        figures: {cot: 0.19329712489540915, entry: 0.1935552469940869}
      - name: starts
        passed: true
        summary: every start within +-0.03 m/s of 0.80
        figures: {}
      - name: floquet_max
        passed: true
        summary: floquet_max 0.141 (<= 0.8 needed)
        figures: {floquet_max: 0.1414845102888704, max: 0.8}
      - name: pushes
        passed: true
        summary: 6/6 pushes recovered
        figures: {recovered: 6, total: 6}
      - name: model_error
        passed: true
        summary: 97/100 model-error draws walked (>= 90 needed)
        figures: {walked: 97, fell: 3, run: 100, draws: 100, sigma: 0.1, seed: 0}
      reason: 'accepted: every check passed and cot_positive 0.1936 -> 0.1933'
