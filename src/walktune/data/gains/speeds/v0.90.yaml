# walktune speed library: 0.90 m/s in `joints`. Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.8823, fig5 0.879, fig6 0.8806;
# cot_positive 0.198, cot_elements 0.2288, double support 0.1478 (means over the starts);
# floquet_max 0.05373; push margins (0.2 s at mid-stance) forward 559.4 N, backward 446.9 N;
# worst |torque| 259.6 N m.
# check starts: every start within +-0.03 m/s of 0.90
# check floquet_max: floquet_max 0.054 (<= 0.8 needed)
# check pushes: 6/6 pushes recovered
# check model_error: 97/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): accepted: every check passed and cot_positive 0.2061 -> 0.1980; as: walktune optimize --gains results/libtime/refined/v0.90.start.yaml --initial fig4 --actuation joints --speed 0.9 --speed-tol 0.02 --space results/libtime/refined/v0.90.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir results/libtime/speeds --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.90
description: walktune speed library entry for 0.90 m/s in joints
th_b: 82.63595546866308
states:
  1: {k_d1: 378.18886023500954, k_d2: 918.6141970353636, k_d3: 34.3454553294598, k_d4: 8.391563019622671,
    b_d1: 39.37657749968408, b_d2: 270.60756231574544, b_d3: 5, b_d4: 7.172324080381363, th_l: 75.1930235741022,
    th_a: 0}
  2: {k_d1: 378.18886023500954, k_d2: 30.39345470266557, k_d3: 30, k_d4: 15.389263774973056, b_d1: 39.37657749968408,
    b_d2: 1, b_d3: 5, b_d4: 9.692046201568285, th_l: 106.85928680841552, th_a: 0}
  3: {k_d1: 378.18886023500954, k_d2: 72.04265112300668, k_d3: 0, k_d4: 5, b_d1: 39.37657749968408, b_d2: 1,
    b_d3: 1.569178186123466, b_d4: 1, th_l: 122, th_a: 7.1317284792650595}
  4: {k_d1: 378.18886023500954, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 39.37657749968408, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.90
  trial: 100
  storage: results/libtime/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.9
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.8822852336970748, cot_positive: 0.19814427708131002, cot_elements: 0.2295572304465958,
          double_support: 0.14957435498376803, peak_torque: 259.5873111231822}
        fig5: {status: walking, speed: 0.8789841870231161, cot_positive: 0.1872802645999328, cot_elements: 0.2162395390147876,
          double_support: 0.14422977205091597, peak_torque: 259.5836794549904}
        fig6: {status: walking, speed: 0.8806024322752799, cot_positive: 0.20853744813287345, cot_elements: 0.24071820238607125,
          double_support: 0.14956972960611878, peak_torque: 259.5882129205449}
      walked: true
      speed: 0.8806239509984902
      cot_positive: 0.19798732993803878
      cot_elements: 0.22883832394915152
      double_support: 0.14779128554693424
      peak_torque: 259.5882129205449
      floquet_max: 0.05373438185192723
      push_forward: 559.375
      push_backward: 446.875
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 0.90
      figures: {}
    - name: floquet_max
      passed: true
      summary: floquet_max 0.054 (<= 0.8 needed)
      figures: {floquet_max: 0.05373438185192723, max: 0.8}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 97/100 model-error draws walked (>= 90 needed)
      figures: {walked: 97, fell: 3, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir
      results/libtime/speeds --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/libtime/refined/v0.90.start.yaml --initial fig4 --actuation
        joints --speed 0.9 --speed-tol 0.02 --space results/libtime/refined/v0.90.space.yaml --max-iter
        4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime
        --out-dir results/libtime/speeds --no-progress
      refiner:
        values: {k_d2@1: 918.6141970353636, b_d2@1: 270.60756231574544, th_l@1: 75.1930235741022, k_d2@2: 30.39345470266557,
          th_l@2: 106.85928680841552, k_d2@3: 72.04265112300668, k_d3@1: 34.3454553294598, b_d3@3: 1.569178186123466,
          k_d4@1: 8.391563019622671, k_d4@2: 15.389263774973056, b_d4@1: 7.172324080381363, b_d4@2: 9.692046201568285,
          th_a@3: 7.1317284792650595, th_b: 82.63595546866308, k_d1: 378.18886023500954, b_d1: 39.37657749968408}
        summary: 'IPOPT Maximum_Iterations_Exceeded after 32 iterations; verified round 8, iterate 1:
          cot_positive 0.1981 at 0.8823 m/s (from fig4)'
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 32, seconds: 135.27508667300572,
          nlp_start_cot: 0.2008530655234184, nlp_cot: 0.19627081075178096, candidate: 'round 8, iterate
            1', floquet_max_nlp: 0.04487680233292507, cpu_seconds: 94.87140618200004, sim_cot_positive: 0.19805205529923822,
          sim_speed: 0.8822881636762681}
      accepted: true
      figures:
        per_start:
          fig4: {status: walking, speed: 0.8822852336970748, cot_positive: 0.19814427708131002, cot_elements: 0.2295572304465958,
            double_support: 0.14957435498376803, peak_torque: 259.5873111231822}
          fig5: {status: walking, speed: 0.8789841870231161, cot_positive: 0.1872802645999328, cot_elements: 0.2162395390147876,
            double_support: 0.14422977205091597, peak_torque: 259.5836794549904}
          fig6: {status: walking, speed: 0.8806024322752799, cot_positive: 0.20853744813287345, cot_elements: 0.24071820238607125,
            double_support: 0.14956972960611878, peak_torque: 259.5882129205449}
        walked: true
        speed: 0.8806239509984902
        cot_positive: 0.19798732993803878
        cot_elements: 0.22883832394915152
        double_support: 0.14779128554693424
        peak_torque: 259.5882129205449
        floquet_max: 0.05373438185192723
        push_forward: 559.375
        push_backward: 446.875
      checks:
      - name: cost
        passed: true
        summary: cot_positive 0.1980 against the entry's 0.2061 (must be lower)
        figures: {cot: 0.19798732993803878, entry: 0.20608484637653754}
      - name: starts
        passed: true
        summary: every start within +-0.03 m/s of 0.90
        figures: {}
      - name: floquet_max
        passed: true
        summary: floquet_max 0.054 (<= 0.8 needed)
        figures: {floquet_max: 0.05373438185192723, max: 0.8}
      - name: pushes
        passed: true
        summary: 6/6 pushes recovered
        figures: {recovered: 6, total: 6}
      - name: model_error
        passed: true
        summary: 97/100 model-error draws walked (>= 90 needed)
        figures: {walked: 97, fell: 3, run: 100, draws: 100, sigma: 0.1, seed: 0}
      reason: 'accepted: every check passed and cot_positive 0.2061 -> 0.1980'
