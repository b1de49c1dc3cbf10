# walktune speed library: 0.81 m/s in `joints` (issue 10). Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.796, fig5 0.7923, fig6 0.8001;
# cot_positive 0.1795, cot_elements 0.2047, double support 0.148 (means over the starts);
# floquet_max 0.2617; push margins (0.2 s at mid-stance) forward 362.5 N, backward 137.5 N;
# worst |torque| 280.7 N m.
# check starts: every start within +-0.03 m/s of 0.81
# check pushes: 6/6 pushes recovered
# check model_error: 95/100 model-error draws walked (>= 90 needed)
# made by: walktune library studies/speed_library.yaml --speeds 0.81 --work-dir results/lib3 --out-dir results/lib3/speeds --workers 2 --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.81
description: walktune speed library entry for 0.81 m/s in joints
th_b: 82.27526320008182
states:
  1: {k_d1: 357.9324535273132, k_d2: 887.3774734647559, k_d3: 23.468234202349688, k_d4: 8.306111391895783,
    b_d1: 47.911525209442104, b_d2: 339.6537413489563, b_d3: 5, b_d4: 7.112580825647904, th_l: 72.03008678582123,
    th_a: 0}
  2: {k_d1: 357.9324535273132, k_d2: 36.17588759733072, k_d3: 30, k_d4: 12.701713112719043, b_d1: 47.911525209442104,
    b_d2: 1, b_d3: 5, b_d4: 13.34632781153291, th_l: 111.7792414058614, th_a: 0}
  3: {k_d1: 357.9324535273132, k_d2: 71.45824119045847, k_d3: 0, k_d4: 5, b_d1: 47.911525209442104, b_d2: 1,
    b_d3: 1.4822189337875284, b_d4: 1, th_l: 122, th_a: 6.596363837864362}
  4: {k_d1: 357.9324535273132, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 47.911525209442104, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.81
  trial: 99
  storage: results/lib3/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.81
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.7960065515497204, cot_positive: 0.17794855461652362, cot_elements: 0.20228010351827266,
          double_support: 0.14319059846300758, peak_torque: 280.7244054891686}
        fig5: {status: walking, speed: 0.7923459655520287, cot_positive: 0.17942553380719667, cot_elements: 0.2028895778922793,
          double_support: 0.1402523527524842, peak_torque: 280.7147485330457}
        fig6: {status: walking, speed: 0.8000571009544201, cot_positive: 0.1812337522386348, cot_elements: 0.20901722373036824,
          double_support: 0.1606986374909031, peak_torque: 280.6850500254185}
      walked: true
      speed: 0.7961365393520564
      cot_positive: 0.1795359468874517
      cot_elements: 0.20472896838030674
      double_support: 0.14804719623546495
      peak_torque: 280.7244054891686
      floquet_max: 0.2617036651090687
      push_forward: 362.5
      push_backward: 137.5
    checks:
    - name: starts
      passed: true
      summary: every start within +-0.03 m/s of 0.81
      figures: {}
    - name: pushes
      passed: true
      summary: 6/6 pushes recovered
      figures: {recovered: 6, total: 6}
    - name: model_error
      passed: true
      summary: 95/100 model-error draws walked (>= 90 needed)
      figures: {walked: 95, fell: 5, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --speeds 0.81 --work-dir results/lib3 --out-dir
      results/lib3/speeds --workers 2 --no-progress
