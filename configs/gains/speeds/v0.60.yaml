# walktune speed library: 0.60 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.6138, fig5 0.6105, fig6 0.6152;
# cot_positive 0.1566, cot_elements 0.183, double support 0.1963 (means over the starts);
# floquet_max 0.3215; push margins (0.2 s at mid-stance) forward 59.38 N, backward 25 N;
# worst |torque| 299.2 N m.
# check starts: every start within +-0.03 m/s of 0.60
# check pushes: 6/6 pushes recovered
# check model_error: 93/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): rejected: pushes: 5/6 pushes recovered; not: fig6 -200 N @ 5.8 s (fell: torso centre of mass too low at t = 7.581 s); as: walktune optimize --gains results/lib3/refined/v0.60.start.yaml --initial fig4 --actuation joints --speed 0.6 --speed-tol 0.02 --space results/lib3/refined/v0.60.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --speeds 0.6 --work-dir results/lib3 --out-dir results/lib3/speeds --workers 2 --timeout 720 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.60
description: walktune speed library entry for 0.60 m/s in joints
th_b: 82.40392597293032
states:
  1: {k_d1: 416.603696737501, k_d2: 881.5563574137352, k_d3: 25.40596810874093, k_d4: 13.99069964511647,
    b_d1: 46.90325739373628, b_d2: 374.36964486385136, b_d3: 5, b_d4: 10.336272743603113, th_l: 74.58342478499227,
    th_a: 0}
  2: {k_d1: 416.603696737501, k_d2: 20.368633494391265, k_d3: 30, k_d4: 13.0344927699753, b_d1: 46.90325739373628,
    b_d2: 1, b_d3: 5, b_d4: 25.871882475309498, th_l: 115.21952236493122, th_a: 0}
  3: {k_d1: 416.603696737501, k_d2: 73.21855439146049, k_d3: 0, k_d4: 5, b_d1: 46.90325739373628, b_d2: 1,
    b_d3: 1.6765324982868264, b_d4: 1, th_l: 122, th_a: 9.835630590498138}
  4: {k_d1: 416.603696737501, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 46.90325739373628, b_d2: 0, b_d3: 5, b_d4: 1,
    th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.60
  trial: 60
  storage: results/lib3/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.6
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.6138348065944862, cot_positive: 0.1557030088399738, cot_elements: 0.18212322061595201,
          double_support: 0.1971127946117246, peak_torque: 295.5468749182066}
        fig5: {status: walking, speed: 0.6105208865259724, cot_positive: 0.15723116484896243, cot_elements: 0.18161023902237025,
          double_support: 0.18857455149436878, peak_torque: 295.12239522010645}
        fig6: {status: walking, speed: 0.6151772144405788, cot_positive: 0.15698498687123053, cot_elements: 0.1853886315224776,
          double_support: 0.2031238894569265, peak_torque: 299.17175753683415}
      walked: true
      speed: 0.613177635853679
      cot_positive: 0.15663972018672226
      cot_elements: 0.18304069705359996
      double_support: 0.19627041185433994
      peak_torque: 299.17175753683415
      floquet_max: 0.32145233680512486
      push_forward: 59.375
      push_backward: 25.0
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 0.60
      figures: {}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 93/100 model-error draws walked (>= 90 needed)
      figures: {walked: 93, fell: 7, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --speeds 0.6 --work-dir results/lib3 --out-dir
      results/lib3/speeds --workers 2 --timeout 720 --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/lib3/refined/v0.60.start.yaml --initial fig4 --actuation
        joints --speed 0.6 --speed-tol 0.02 --space results/lib3/refined/v0.60.space.yaml --max-iter 4
        --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --speeds 0.6,0.7,0.8,0.9,1.0,1.1,1.2
        --work-dir results/lib3 --workers 1 --no-progress
      refiner:
        values: {k_d2@1: 915.1907248597296, b_d2@1: 329.749490620197, th_l@1: 77.58342166594092, k_d2@2: 24.441780954517636,
          th_l@2: 118.21872463081935, k_d2@3: 70.72720517251294, k_d3@1: 25.40596810921898, b_d3@3: 1.5992540474065204,
          k_d4@1: 11.19632185591354, k_d4@2: 15.639695914109861, b_d4@1: 10.067302847975585, b_d4@2: 27.783192941919175,
          th_a@3: 9.86175972169719, th_b: 81.75202345597856, k_d1: 495.31881298376607, b_d1: 43.777473775551684}
        summary: 'IPOPT Maximum_Iterations_Exceeded after 20 iterations; verified round 4, IPOPT''s final
          point: cot_positive 0.1463 at 0.5931 m/s (from fig4)'
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 20, seconds: 109.25526237099257,
          nlp_start_cot: 0.161455300970859, nlp_cot: 0.15511284609949613, candidate: 'round 4, IPOPT''s
            final point', floquet_max_nlp: 0.19160741218003813, cpu_seconds: 72.0015615210001, sim_cot_positive: 0.14632143066913172,
          sim_speed: 0.5930763432446948}
      accepted: false
      figures:
        per_start:
          fig4: {status: walking, speed: 0.5931197810256663, cot_positive: 0.1466911040559258, cot_elements: 0.17619079527871487,
            double_support: 0.1949453941482341, peak_torque: 272.50655134830254}
          fig5: {status: walking, speed: 0.5884114573918592, cot_positive: 0.14871341194662674, cot_elements: 0.17539772034380674,
            double_support: 0.18014325628128702, peak_torque: 272.5053568801818}
          fig6: {status: walking, speed: 0.5940487210798426, cot_positive: 0.14833351422536298, cot_elements: 0.18185296891452257,
            double_support: 0.2062844376620605, peak_torque: 276.73410825384184}
        walked: true
        speed: 0.5918599864991226
        cot_positive: 0.14791267674263853
        cot_elements: 0.1778138281790147
        double_support: 0.19379102936386053
        peak_torque: 276.73410825384184
        floquet_max: 0.1916998810285997
        push_forward: 318.75
        push_backward: 65.625
      checks:
      - name: cost
        passed: true
        summary: cot_positive 0.1479 against the entry's 0.1566 (must be lower)
        figures: {cot: 0.14791267674263853, entry: 0.15663972018672226}
      - name: starts
        passed: true
        summary: every start within +-0.03 m/s of 0.60
        figures: {}
      - name: floquet_max
        passed: true
        summary: floquet_max 0.192 (<= 0.8 needed)
        figures: {floquet_max: 0.1916998810285997, max: 0.8}
      - name: pushes
        passed: false
        summary: '5/6 pushes recovered; not: fig6 -200 N @ 5.8 s (fell: torso centre of mass too low at
          t = 7.581 s)'
        figures: {recovered: 5, total: 6}
      reason: 'rejected: pushes: 5/6 pushes recovered; not: fig6 -200 N @ 5.8 s (fell: torso centre of
        mass too low at t = 7.581 s)'
