# walktune speed library: 0.90 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.9241, fig5 0.9285, fig6 0.9201;
# cot_positive 0.2572, cot_elements 0.2857, double support 0.1422 (means over the starts);
# floquet_max 0.04794; push margins (0.2 s at mid-stance) forward 525 N, backward 396.9 N;
# worst |torque| 287.3 N m.
# check starts: every start within +-0.03 m/s of 0.90
# check pushes: 6/6 pushes recovered
# check model_error: 96/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): not refined: the optimiser verified nothing (IPOPT Maximum_Iterations_Exceeded after 4 iterations; nothing verified (from fig5 the gait walks 0.9285 m/s, outside the target band [0.875, 0.925])); as: walktune optimize --gains results/lib3/refined/v0.90.start.yaml --initial fig4 --actuation joints --speed 0.9 --speed-tol 0.02 --space results/lib3/refined/v0.90.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --speeds 0.9,1.0,1.1,1.2 --work-dir results/lib3 --out-dir results/lib3/speeds --workers 2 --timeout 3000 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.90
description: walktune speed library entry for 0.90 m/s in joints
th_b: 80.61276914109698
states:
  1: {k_d1: 440.9061141490434, k_d2: 987.5501521651689, k_d3: 31.057934894745507, k_d4: 6.785354673749965,
    b_d1: 49.93287653145598, b_d2: 299.75320526215734, b_d3: 5, b_d4: 8.789149662172235, th_l: 74.29546394631424,
    th_a: 0}
  2: {k_d1: 440.9061141490434, k_d2: 28.225629481867223, k_d3: 30, k_d4: 22.380010372096958, b_d1: 49.93287653145598,
    b_d2: 1, b_d3: 5, b_d4: 17.158567706114944, th_l: 108.45787975618904, th_a: 0}
  3: {k_d1: 440.9061141490434, k_d2: 108.09536798685241, k_d3: 0, k_d4: 5, b_d1: 49.93287653145598, b_d2: 1,
    b_d3: 2.347024776273987, b_d4: 1, th_l: 122, th_a: 7.457175542617611}
  4: {k_d1: 440.9061141490434, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 49.93287653145598, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.90
  trial: 30
  storage: results/lib3/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.9
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.9241010667663423, cot_positive: 0.25849548085901003, cot_elements: 0.287007770688293,
          double_support: 0.14225874061795823, peak_torque: 287.26989730420405}
        fig5: {status: walking, speed: 0.928487732935284, cot_positive: 0.25953811380176656, cot_elements: 0.2906631749901128,
          double_support: 0.15514489582060076, peak_torque: 287.2692104998722}
        fig6: {status: walking, speed: 0.9200898424930619, cot_positive: 0.2535396079716828, cot_elements: 0.27932239598638503,
          double_support: 0.12928595574057072, peak_torque: 287.26934775437354}
      walked: true
      speed: 0.924226214064896
      cot_positive: 0.2571910675441531
      cot_elements: 0.28566444722159695
      double_support: 0.14222986405970992
      peak_torque: 287.26989730420405
      floquet_max: 0.04793555387530249
      push_forward: 525.0
      push_backward: 396.875
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 0.90
      figures: {}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 96/100 model-error draws walked (>= 90 needed)
      figures: {walked: 96, fell: 4, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --speeds 0.9,1.0,1.1,1.2 --work-dir results/lib3
      --out-dir results/lib3/speeds --workers 2 --timeout 3000 --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/lib3/refined/v0.90.start.yaml --initial fig4 --actuation
        joints --speed 0.9 --speed-tol 0.02 --space results/lib3/refined/v0.90.space.yaml --max-iter 4
        --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --speeds 0.6,0.7,0.8,0.9,1.0,1.1,1.2
        --work-dir results/lib3 --workers 1 --no-progress
      refiner:
        values: null
        summary: IPOPT Maximum_Iterations_Exceeded after 4 iterations; nothing verified (from fig5 the
          gait walks 0.9285 m/s, outside the target band [0.875, 0.925])
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 4, seconds: 15.202152057994681,
          nlp_start_cot: 0.24314418940594426, nlp_cot: 0.24314421705707176, candidate: '', floquet_max_nlp: .nan,
          cpu_seconds: 9.871977199000014}
      accepted: false
      figures: null
      checks: []
      reason: 'not refined: the optimiser verified nothing (IPOPT Maximum_Iterations_Exceeded after 4
        iterations; nothing verified (from fig5 the gait walks 0.9285 m/s, outside the target band [0.875,
        0.925]))'
