# walktune speed library: 0.81 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.8012, fig5 0.801, fig6 0.8;
# cot_positive 0.1795, cot_elements 0.2105, double support 0.1456 (means over the starts);
# floquet_max 0.03846; push margins (0.2 s at mid-stance) forward 543.8 N, backward 412.5 N;
# worst |torque| 281.8 N m.
# check starts: every start within +-0.03 m/s of 0.81
# check push_margin: push margins 544 / 412 N (forward / backward; >= 370 N needed)
# check pushes: 6/6 pushes recovered
# check model_error: 91/100 model-error draws walked (>= 90 needed)
# made by: walktune library studies/speed_library.yaml --speeds 0.81 --work-dir results/lib4 --out-dir results/lib4/speeds --workers 1 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.81
description: walktune speed library entry for 0.81 m/s in joints
th_b: 82.70518602880611
states:
  1: {k_d1: 377.8685609668064, k_d2: 906.5363237942615, k_d3: 27.629452298923695, k_d4: 8.7962418104418,
    b_d1: 47.214776473450286, b_d2: 328.34077669326945, b_d3: 5, b_d4: 6.932940010426149, th_l: 73.0558008509236,
    th_a: 0}
  2: {k_d1: 377.8685609668064, k_d2: 37.27889441959822, k_d3: 30, k_d4: 13.53235341886445, b_d1: 47.214776473450286,
    b_d2: 1, b_d3: 5, b_d4: 13.316066688355177, th_l: 111.50164663243773, th_a: 0}
  3: {k_d1: 377.8685609668064, k_d2: 66.46877227069044, k_d3: 0, k_d4: 5, b_d1: 47.214776473450286, b_d2: 1,
    b_d3: 1.2143616134157014, b_d4: 1, th_l: 122, th_a: 6.374155893383456}
  4: {k_d1: 377.8685609668064, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 47.214776473450286, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.81
  trial: 45
  storage: results/lib4/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.81
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.801172714698545, cot_positive: 0.18195320325440914, cot_elements: 0.2133328108390411,
          double_support: 0.14563237690761657, peak_torque: 281.78338144309544}
        fig5: {status: walking, speed: 0.8009910073315482, cot_positive: 0.170290396436103, cot_elements: 0.19976264613300526,
          double_support: 0.14563274406898435, peak_torque: 281.7840734567944}
        fig6: {status: walking, speed: 0.7999593040874476, cot_positive: 0.18633436407385612, cot_elements: 0.21828048153572815,
          double_support: 0.14563355923891272, peak_torque: 281.782327246954}
      walked: true
      speed: 0.8007076753725135
      cot_positive: 0.17952598792145605
      cot_elements: 0.21045864616925816
      double_support: 0.14563289340517124
      peak_torque: 281.7840734567944
      floquet_max: 0.03846456483657055
      push_forward: 543.75
      push_backward: 412.5
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 0.81
      figures: {}
    - name: push_margin
      passed: true
      summary: push margins 544 / 412 N (forward / backward; >= 370 N needed)
      figures: {forward: 543.75, backward: 412.5, min: 370.0}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 91/100 model-error draws walked (>= 90 needed)
      figures: {walked: 91, fell: 9, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --speeds 0.81 --work-dir results/lib4 --out-dir
      results/lib4/speeds --workers 1 --no-progress
