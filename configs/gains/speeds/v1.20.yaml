# walktune speed library: 1.20 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 1.189, fig5 1.189, fig6 1.189;
# cot_positive 0.2974, cot_elements 0.3657, double support 0.1281 (means over the starts);
# floquet_max 0.05547; push margins (0.2 s at mid-stance) forward 125 N, backward 412.5 N;
# worst |torque| 442.8 N m.
# check starts: every start within +-0.03 m/s of 1.20
# check pushes: 6/6 pushes recovered
# check model_error: 95/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): not refined: the optimiser verified nothing (IPOPT Maximum_Iterations_Exceeded after 4 iterations; nothing verified (no candidate simulated)); as: walktune optimize --gains results/lib3/refined/v1.20.start.yaml --initial fig4 --actuation joints --speed 1.2 --speed-tol 0.02 --space results/lib3/refined/v1.20.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --speeds 1.2 --work-dir results/lib3 --out-dir results/lib3/speeds --workers 2 --timeout 1380 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v1.20
description: walktune speed library entry for 1.20 m/s in joints
th_b: 80.12890274665767
states:
  1: {k_d1: 283.49598244096273, k_d2: 1118.85213791646, k_d3: 53.72517115994408, k_d4: 5.037743042049309,
    b_d1: 42.27061276243601, b_d2: 272.8212884496659, b_d3: 5, b_d4: 4.3736963955320665, th_l: 75.61366670140218,
    th_a: 0}
  2: {k_d1: 283.49598244096273, k_d2: 23.097927741349164, k_d3: 30, k_d4: 20.59545921458101, b_d1: 42.27061276243601,
    b_d2: 1, b_d3: 5, b_d4: 27.64854780611404, th_l: 109.44724343627416, th_a: 0}
  3: {k_d1: 283.49598244096273, k_d2: 110.91865768063127, k_d3: 0, k_d4: 5, b_d1: 42.27061276243601, b_d2: 1,
    b_d3: 2.8912231930016445, b_d4: 1, th_l: 122, th_a: 6.01157999603175}
  4: {k_d1: 283.49598244096273, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 42.27061276243601, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v1.20
  trial: 29
  storage: results/lib3/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 1.2
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 1.1889928905589875, cot_positive: 0.29782273453597335, cot_elements: 0.36653667996277267,
          double_support: 0.12812796784826155, peak_torque: 442.7753760377173}
        fig5: {status: walking, speed: 1.1890449886985215, cot_positive: 0.2940576636733942, cot_elements: 0.3631373454043184,
          double_support: 0.12812832259886128, peak_torque: 442.8176608192258}
        fig6: {status: walking, speed: 1.1889149112384627, cot_positive: 0.3003356871072236, cot_elements: 0.36740304879003,
          double_support: 0.12812810069885341, peak_torque: 442.77943733051137}
      walked: true
      speed: 1.1889842634986572
      cot_positive: 0.29740536177219706
      cot_elements: 0.36569235805237366
      double_support: 0.12812813038199208
      peak_torque: 442.8176608192258
      floquet_max: 0.05547459586072208
      push_forward: 125.0
      push_backward: 412.5
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 1.20
      figures: {}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 95/100 model-error draws walked (>= 90 needed)
      figures: {walked: 95, fell: 5, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --speeds 1.2 --work-dir results/lib3 --out-dir
      results/lib3/speeds --workers 2 --timeout 1380 --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/lib3/refined/v1.20.start.yaml --initial fig4 --actuation
        joints --speed 1.2 --speed-tol 0.02 --space results/lib3/refined/v1.20.space.yaml --max-iter 4
        --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --speeds 0.6,0.7,0.8,0.9,1.0,1.1,1.2
        --work-dir results/lib3 --workers 1 --no-progress
      refiner:
        values: null
        summary: IPOPT Maximum_Iterations_Exceeded after 4 iterations; nothing verified (no candidate
          simulated)
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 4, seconds: 21.008096892997855,
          nlp_start_cot: 0.312733844826704, nlp_cot: 0.30851556725264634, candidate: '', floquet_max_nlp: .nan,
          cpu_seconds: 16.472551351999982}
      accepted: false
      figures: null
      checks: []
      reason: 'not refined: the optimiser verified nothing (IPOPT Maximum_Iterations_Exceeded after 4
        iterations; nothing verified (no candidate simulated))'
