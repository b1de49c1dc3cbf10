# walktune speed library: 1.20 m/s in `joints`. Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 1.225, fig5 1.217, fig6 1.226;
# cot_positive 0.2422, cot_elements 0.3321, double support 0.09448 (means over the starts);
# floquet_max 0.1479; push margins (0.2 s at mid-stance) forward 25 N, backward 290.6 N;
# worst |torque| 425.7 N m.
# check starts: every start within +-0.03 m/s of 1.20
# check pushes: 6/6 pushes recovered
# check model_error: 96/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): not refined: the optimiser verified nothing (the entry's gait from fig4 gives no stride to optimise: its stride's phase 2 ends at a 'mode' event (act=010011 slide=000010) that no guard of the phase's mode expresses; the nearest, guard slide_lo[0], is 0.00387 from 0 (scaled); the NLP cannot refine this gait); as: walktune optimize --gains results/libtime/refined/v1.20.start.yaml --initial fig4 --actuation joints --speed 1.2 --speed-tol 0.02 --space results/libtime/refined/v1.20.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir results/libtime/speeds --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v1.20
description: walktune speed library entry for 1.20 m/s in joints
th_b: 79.72613138351589
states:
  1: {k_d1: 314.6051855643937, k_d2: 1048.0117600082558, k_d3: 29.196341114901486, k_d4: 16.800096620081998,
    b_d1: 51.403933407408054, b_d2: 198.1057316335275, b_d3: 5, b_d4: 4.280679546811316, th_l: 76.41672879116923,
    th_a: 0}
  2: {k_d1: 314.6051855643937, k_d2: 25.694498401673663, k_d3: 30, k_d4: 12.782807634502504, b_d1: 51.403933407408054,
    b_d2: 1, b_d3: 5, b_d4: 6.687569711142564, th_l: 106.12819507564292, th_a: 0}
  3: {k_d1: 314.6051855643937, k_d2: 93.4880008292798, k_d3: 0, k_d4: 5, b_d1: 51.403933407408054, b_d2: 1,
    b_d3: 1.7275438004728727, b_d4: 1, th_l: 122, th_a: 2.9650591178587815}
  4: {k_d1: 314.6051855643937, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 51.403933407408054, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v1.20
  trial: 56
  storage: results/libtime/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 1.2
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 1.2246761017980874, cot_positive: 0.2373355016761523, cot_elements: 0.32735349647171164,
          double_support: 0.09778720824749634, peak_torque: 425.51188167438767}
        fig5: {status: walking, speed: 1.2167230477143165, cot_positive: 0.2435099861266188, cot_elements: 0.33006711795350624,
          double_support: 0.08788452586452955, peak_torque: 425.5866762485813}
        fig6: {status: walking, speed: 1.2264348808292955, cot_positive: 0.24583029893981118, cot_elements: 0.3387910477417427,
          double_support: 0.09778270104341207, peak_torque: 425.7005730162307}
      walked: true
      speed: 1.2226113434472332
      cot_positive: 0.24222526224752747
      cot_elements: 0.3320705540556535
      double_support: 0.09448481171847932
      peak_torque: 425.7005730162307
      floquet_max: 0.1478791378887969
      push_forward: 25.0
      push_backward: 290.625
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
      summary: 96/100 model-error draws walked (>= 90 needed)
      figures: {walked: 96, fell: 4, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir
      results/libtime/speeds --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/libtime/refined/v1.20.start.yaml --initial fig4 --actuation
        joints --speed 1.2 --speed-tol 0.02 --space results/libtime/refined/v1.20.space.yaml --max-iter
        4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime
        --out-dir results/libtime/speeds --no-progress
      refiner:
        values: null
        summary: 'the entry''s gait from fig4 gives no stride to optimise: its stride''s phase 2 ends
          at a ''mode'' event (act=010011 slide=000010) that no guard of the phase''s mode expresses;
          the nearest, guard slide_lo[0], is 0.00387 from 0 (scaled); the NLP cannot refine this gait'
        info: {}
      accepted: false
      figures: null
      checks: []
      reason: 'not refined: the optimiser verified nothing (the entry''s gait from fig4 gives no stride
        to optimise: its stride''s phase 2 ends at a ''mode'' event (act=010011 slide=000010) that no
        guard of the phase''s mode expresses; the nearest, guard slide_lo[0], is 0.00387 from 0 (scaled);
        the NLP cannot refine this gait)'
