# walktune speed library: 1.00 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.9709, fig5 0.9704, fig6 0.973;
# cot_positive 0.2293, cot_elements 0.2594, double support 0.1379 (means over the starts);
# floquet_max 0.3258; push margins (0.2 s at mid-stance) forward 362.5 N, backward 509.4 N;
# worst |torque| 294.8 N m.
# check starts: every start within +-0.03 m/s of 1.00
# check pushes: 6/6 pushes recovered
# check model_error: 98/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): not refined: the optimiser verified nothing (IPOPT Maximum_Iterations_Exceeded after 4 iterations; nothing verified (no candidate simulated)); as: walktune optimize --gains results/lib3/refined/v1.00.start.yaml --initial fig4 --actuation joints --speed 1 --speed-tol 0.02 --space results/lib3/refined/v1.00.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --speeds 0.9,1.0,1.1,1.2 --work-dir results/lib3 --out-dir results/lib3/speeds --workers 2 --timeout 3000 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v1.00
description: walktune speed library entry for 1.00 m/s in joints
th_b: 81.01766500352295
states:
  1: {k_d1: 389.2079715410323, k_d2: 1055.568656525938, k_d3: 48.807481563291354, k_d4: 6.953352120895147,
    b_d1: 55.72922372846005, b_d2: 281.22695957848873, b_d3: 5, b_d4: 5.677493719846169, th_l: 76.34144887004223,
    th_a: 0}
  2: {k_d1: 389.2079715410323, k_d2: 27.458466170611732, k_d3: 30, k_d4: 17.03778688003061, b_d1: 55.72922372846005,
    b_d2: 1, b_d3: 5, b_d4: 17.777443361844817, th_l: 107.8521493482792, th_a: 0}
  3: {k_d1: 389.2079715410323, k_d2: 117.36278007716857, k_d3: 0, k_d4: 5, b_d1: 55.72922372846005, b_d2: 1,
    b_d3: 2.393912627179815, b_d4: 1, th_l: 122, th_a: 6.5027252674185565}
  4: {k_d1: 389.2079715410323, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 55.72922372846005, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v1.00
  trial: 30
  storage: results/lib3/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 1.0
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.9708954644438718, cot_positive: 0.2294209820555477, cot_elements: 0.2596234017952,
          double_support: 0.13793378138724605, peak_torque: 294.7799683537608}
        fig5: {status: walking, speed: 0.970439007965143, cot_positive: 0.23016426305701024, cot_elements: 0.26053188754412315,
          double_support: 0.13793034234286683, peak_torque: 294.78466421916823}
        fig6: {status: walking, speed: 0.9729658301039878, cot_positive: 0.22834108540827713, cot_elements: 0.25809135648353987,
          double_support: 0.1379321789414023, peak_torque: 294.7813093482445}
      walked: true
      speed: 0.971433434171001
      cot_positive: 0.22930877684027837
      cot_elements: 0.259415548607621
      double_support: 0.13793210089050506
      peak_torque: 294.78466421916823
      floquet_max: 0.3258118899891168
      push_forward: 362.5
      push_backward: 509.375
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
      summary: 98/100 model-error draws walked (>= 90 needed)
      figures: {walked: 98, fell: 2, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --speeds 0.9,1.0,1.1,1.2 --work-dir results/lib3
      --out-dir results/lib3/speeds --workers 2 --timeout 3000 --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/lib3/refined/v1.00.start.yaml --initial fig4 --actuation
        joints --speed 1 --speed-tol 0.02 --space results/lib3/refined/v1.00.space.yaml --max-iter 4 --rounds
        8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --speeds 0.6,0.7,0.8,0.9,1.0,1.1,1.2
        --work-dir results/lib3 --workers 1 --no-progress
      refiner:
        values: null
        summary: IPOPT Maximum_Iterations_Exceeded after 4 iterations; nothing verified (no candidate
          simulated)
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 4, seconds: 17.42650655300531, nlp_start_cot: 0.24351701832753359,
          nlp_cot: 0.24354408308370434, candidate: '', floquet_max_nlp: .nan, cpu_seconds: 7.70459920899998}
      accepted: false
      figures: null
      checks: []
      reason: 'not refined: the optimiser verified nothing (IPOPT Maximum_Iterations_Exceeded after 4
        iterations; nothing verified (no candidate simulated))'
