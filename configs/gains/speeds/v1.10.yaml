# walktune speed library: 1.10 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 1.1, fig5 1.1, fig6 1.105;
# cot_positive 0.238, cot_elements 0.2888, double support 0.1196 (means over the starts);
# floquet_max 0.119; push margins (0.2 s at mid-stance) forward 353.1 N, backward 575 N;
# worst |torque| 360.4 N m.
# check starts: every start within +-0.03 m/s of 1.10
# check pushes: 6/6 pushes recovered
# check model_error: 93/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): rejected: model_error: stopped after 75 of 100 draws: 11 fell (at most 10 allowed), 64 walked; as: walktune optimize --gains results/lib3/refined/v1.10.start.yaml --initial fig4 --actuation joints --speed 1.1 --speed-tol 0.02 --space results/lib3/refined/v1.10.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --speeds 0.9,1.0,1.1,1.2 --work-dir results/lib3 --out-dir results/lib3/speeds --workers 2 --timeout 3000 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v1.10
description: walktune speed library entry for 1.10 m/s in joints
th_b: 81.86911169369844
states:
  1: {k_d1: 318.4744288956212, k_d2: 1047.550659040217, k_d3: 48.07199169762375, k_d4: 5.4342920605837834,
    b_d1: 58.042396898820634, b_d2: 275.21899551061375, b_d3: 5, b_d4: 4.037735065427052, th_l: 74.37904493729891,
    th_a: 0}
  2: {k_d1: 318.4744288956212, k_d2: 23.11644113182171, k_d3: 30, k_d4: 20.82021423902903, b_d1: 58.042396898820634,
    b_d2: 1, b_d3: 5, b_d4: 24.2196812613926, th_l: 109.15908482033981, th_a: 0}
  3: {k_d1: 318.4744288956212, k_d2: 117.82820498725044, k_d3: 0, k_d4: 5, b_d1: 58.042396898820634, b_d2: 1,
    b_d3: 2.614534498401603, b_d4: 1, th_l: 122, th_a: 6.88549979474962}
  4: {k_d1: 318.4744288956212, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 58.042396898820634, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v1.10
  trial: 75
  storage: results/lib3/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 1.1
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 1.100172940323431, cot_positive: 0.23869666588307545, cot_elements: 0.28948965311661706,
          double_support: 0.11962957609547083, peak_torque: 360.3446575072457}
        fig5: {status: walking, speed: 1.0999964849796549, cot_positive: 0.23900992092244078, cot_elements: 0.290088455434699,
          double_support: 0.11962859807288417, peak_torque: 360.35798119576447}
        fig6: {status: walking, speed: 1.1050940457371186, cot_positive: 0.2364342508375582, cot_elements: 0.28691492434376187,
          double_support: 0.1196017766636425, peak_torque: 360.38013123352505}
      walked: true
      speed: 1.1017544903467347
      cot_positive: 0.23804694588102482
      cot_elements: 0.288831010965026
      double_support: 0.11961998361066584
      peak_torque: 360.38013123352505
      floquet_max: 0.11895525026575275
      push_forward: 353.125
      push_backward: 575.0
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 1.10
      figures: {}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 93/100 model-error draws walked (>= 90 needed)
      figures: {walked: 93, fell: 7, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --speeds 0.9,1.0,1.1,1.2 --work-dir results/lib3
      --out-dir results/lib3/speeds --workers 2 --timeout 3000 --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/lib3/refined/v1.10.start.yaml --initial fig4 --actuation
        joints --speed 1.1 --speed-tol 0.02 --space results/lib3/refined/v1.10.space.yaml --max-iter 4
        --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --speeds 0.6,0.7,0.8,0.9,1.0,1.1,1.2
        --work-dir results/lib3 --workers 1 --no-progress
      refiner:
        values: {k_d2@1: 1033.6192652180719, b_d2@1: 311.36093701033127, th_l@1: 71.3791928809535, k_d2@2: 25.249260044078806,
          th_l@2: 112.11225017411357, k_d2@3: 115.29756637460984, k_d3@1: 48.07199169830457, b_d3@3: 2.539157349574004,
          k_d4@1: 6.513622714916408, k_d4@2: 24.98305836300431, b_d4@1: 3.2301899750474345, b_d4@2: 25.618907598879623,
          th_a@3: 6.948482863689576, th_b: 82.55802817136195, k_d1: 316.876576867241, b_d1: 51.469705991844705}
        summary: 'IPOPT Maximum_Iterations_Exceeded after 32 iterations; verified round 8, IPOPT''s final
          point: cot_positive 0.2320 at 1.0886 m/s (from fig4)'
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 32, seconds: 138.35559837200708,
          nlp_start_cot: 0.24469229575944199, nlp_cot: 0.2366156195884629, candidate: 'round 8, IPOPT''s
            final point', floquet_max_nlp: 0.13640751613173094, cpu_seconds: 88.62179623899988, sim_cot_positive: 0.23197055736061778,
          sim_speed: 1.0886019165584861}
      accepted: false
      figures:
        per_start:
          fig4: {status: walking, speed: 1.0885666040759094, cot_positive: 0.2318903729907554, cot_elements: 0.2877980827352021,
            double_support: 0.11969912128870881, peak_torque: 343.18453317275726}
          fig5: {status: walking, speed: 1.088566560566472, cot_positive: 0.23196600681046187, cot_elements: 0.28798918606067164,
            double_support: 0.11969884516481351, peak_torque: 343.18813728576373}
          fig6: {status: walking, speed: 1.0914306405565855, cot_positive: 0.23030416543206308, cot_elements: 0.28558871021452215,
            double_support: 0.1196115620882063, peak_torque: 343.1441477657583}
        walked: true
        speed: 1.0895212683996556
        cot_positive: 0.23138684841109347
        cot_elements: 0.2871253263367986
        double_support: 0.11966984284724287
        peak_torque: 343.18813728576373
        floquet_max: 0.13645143552432745
        push_forward: 375.0
        push_backward: 540.625
      checks:
      - name: cost
        passed: true
        summary: cot_positive 0.2314 against the entry's 0.2380 (must be lower)
        figures: {cot: 0.23138684841109347, entry: 0.23804694588102482}
      - name: starts
        passed: true
        summary: every start within +-0.03 m/s of 1.10
        figures: {}
      - name: floquet_max
        passed: true
        summary: floquet_max 0.136 (<= 0.8 needed)
        figures: {floquet_max: 0.13645143552432745, max: 0.8}
      - name: pushes
        passed: true
        summary: 6/6 pushes recovered
        figures: {recovered: 6, total: 6}
      - name: model_error
        passed: false
        summary: 'stopped after 75 of 100 draws: 11 fell (at most 10 allowed), 64 walked'
        figures: {walked: 64, fell: 11, run: 75, draws: 100, sigma: 0.1, seed: 0}
      reason: 'rejected: model_error: stopped after 75 of 100 draws: 11 fell (at most 10 allowed), 64
        walked'
