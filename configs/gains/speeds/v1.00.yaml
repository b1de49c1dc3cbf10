# walktune speed library: 1.00 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.9893, fig5 0.9846, fig6 0.9898;
# cot_positive 0.2287, cot_elements 0.286, double support 0.1896 (means over the starts);
# floquet_max 0.1717; push margins (0.2 s at mid-stance) forward 246.9 N, backward 362.5 N;
# worst |torque| 260.2 N m.
# check starts: every start within +-0.03 m/s of 1.00
# check pushes: 6/6 pushes recovered
# check model_error: 91/100 model-error draws walked (>= 90 needed)
# made by: walktune library studies/speed_library.yaml --speeds 0.9,0.7,1.0,0.6 --workers 2 --timeout 1500 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v1.00
description: walktune speed library entry for 1.00 m/s in joints
th_b: 79.7874681798012
states:
  1: {k_d1: 398.76822714587837, k_d2: 944.2764462227532, k_d3: 37.48312046925744, k_d4: 7.099879848965424,
    b_d1: 83.21527231423028, b_d2: 243.49950958350829, b_d3: 5, b_d4: 15, th_l: 74.53661500257328, th_a: 0}
  2: {k_d1: 398.76822714587837, k_d2: 32.06013403191375, k_d3: 30, k_d4: 11.353164677100356, b_d1: 83.21527231423028,
    b_d2: 1, b_d3: 5, b_d4: 15, th_l: 106.84903449123546, th_a: 0}
  3: {k_d1: 398.76822714587837, k_d2: 85.23313977574722, k_d3: 0, k_d4: 5, b_d1: 83.21527231423028, b_d2: 1,
    b_d3: 1.643467356906656, b_d4: 1, th_l: 122, th_a: 3.699918249390628}
  4: {k_d1: 398.76822714587837, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 83.21527231423028, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v1.00
  trial: 175
  storage: results/library/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 1.0
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.9892767807114591, cot_positive: 0.22718203494374656, cot_elements: 0.28394626341548407,
          double_support: 0.18823192773385636, peak_torque: 260.17482005266766}
        fig5: {status: walking, speed: 0.984585575425387, cot_positive: 0.22685808275868283, cot_elements: 0.2817194221016435,
          double_support: 0.17858857045329746, peak_torque: 260.09321023242836}
        fig6: {status: walking, speed: 0.9898350979128215, cot_positive: 0.23203134480179924, cot_elements: 0.2923283690080873,
          double_support: 0.20193497027611454, peak_torque: 259.9709153284573}
      walked: true
      speed: 0.9878991513498893
      cot_positive: 0.22869048750140952
      cot_elements: 0.28599801817507164
      double_support: 0.18958515615442276
      peak_torque: 260.17482005266766
      floquet_max: 0.1717245405584391
      push_forward: 246.875
      push_backward: 362.5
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
      summary: 91/100 model-error draws walked (>= 90 needed)
      figures: {walked: 91, fell: 9, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --speeds 0.9,0.7,1.0,0.6 --workers 2 --timeout
      1500 --no-progress
