# walktune speed library: 0.60 m/s in `joints`. Measured by `walktune library`
# (re-measured by tests/test_library.py within 1 %): speed (m/s) fig4 0.6081, fig5 0.6034, fig6 0.6055;
# cot_positive 0.1537, cot_elements 0.172, double support 0.1817 (means over the starts);
# floquet_max 0.1734; push margins (0.2 s at mid-stance) forward 318.8 N, backward 78.12 N;
# worst |torque| 277.1 N m.
# check starts: every start within +-0.03 m/s of 0.60
# check pushes: 6/6 pushes recovered
# check model_error: 98/100 model-error draws walked (>= 90 needed)
# refine (8 rounds x 4 IPOPT iterations, 16 gains (study) within +-20 % / +-3 deg, speed band +-0.02 m/s): rejected: cost: cot_positive 0.1540 against the entry's 0.1537 (must be lower); as: walktune optimize --gains results/libtime/refined/v0.60.start.yaml --initial fig4 --actuation joints --speed 0.6 --speed-tol 0.02 --space results/libtime/refined/v0.60.space.yaml --max-iter 4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
# made by: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir results/libtime/speeds --no-progress
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_v0.60
description: walktune speed library entry for 0.60 m/s in joints
th_b: 81.59548045655767
states:
  1: {k_d1: 452.5881375645173, k_d2: 916.8831025780869, k_d3: 20.868216034415102, k_d4: 6.2756119965352015,
    b_d1: 40.87510127311408, b_d2: 350.6315888100834, b_d3: 5, b_d4: 11.795710049920816, th_l: 76.5005048352512,
    th_a: 0}
  2: {k_d1: 452.5881375645173, k_d2: 20.04253881031541, k_d3: 30, k_d4: 11.45933070792081, b_d1: 40.87510127311408,
    b_d2: 1, b_d3: 5, b_d4: 20.483722443041827, th_l: 106.80815443092106, th_a: 0}
  3: {k_d1: 452.5881375645173, k_d2: 68.29468792735314, k_d3: 0, k_d4: 5, b_d1: 40.87510127311408, b_d2: 1,
    b_d3: 1.9485493464378252, b_d4: 1, th_l: 122, th_a: 9.356759952775153}
  4: {k_d1: 452.5881375645173, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 40.87510127311408, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: speed_library_v0.60
  trial: 71
  storage: results/libtime/library.log
  library_file: studies/speed_library.yaml
  walktune_version: 0.1.0
  library:
    speed: 0.6
    actuation: joints
    speed_tol: 0.03
    figures:
      per_start:
        fig4: {status: walking, speed: 0.6081146405657054, cot_positive: 0.15325718823587228, cot_elements: 0.17283479110781877,
          double_support: 0.1924513945250581, peak_torque: 274.2102987559542}
        fig5: {status: walking, speed: 0.6033840230678106, cot_positive: 0.15622630747286617, cot_elements: 0.17288817042054153,
          double_support: 0.17093540056732817, peak_torque: 274.2379018288491}
        fig6: {status: walking, speed: 0.6054919027737689, cot_positive: 0.1515502559296001, cot_elements: 0.17013779355341674,
          double_support: 0.18179468289086084, peak_torque: 277.05384512444306}
      walked: true
      speed: 0.6056635221357616
      cot_positive: 0.1536779172127795
      cot_elements: 0.17195358502725902
      double_support: 0.18172715932774905
      peak_torque: 277.05384512444306
      floquet_max: 0.17338498749825793
      push_forward: 318.75
      push_backward: 78.125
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
      summary: 98/100 model-error draws walked (>= 90 needed)
      figures: {walked: 98, fell: 2, run: 100, draws: 100, sigma: 0.1, seed: 0}
    command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime --out-dir
      results/libtime/speeds --no-progress
    refine:
      settings: {rounds: 8, max_iter: 4, trust: 0.2, trust_deg: 3.0, space: study, speed_tol: 0.02, initial: null,
        max_time: null}
      speed_tol: 0.02
      checks_by: SimulatorChecks
      command: walktune optimize --gains results/libtime/refined/v0.60.start.yaml --initial fig4 --actuation
        joints --speed 0.6 --speed-tol 0.02 --space results/libtime/refined/v0.60.space.yaml --max-iter
        4 --rounds 8 --verify-initials fig5,fig6 --out REFINED.yaml
      library_command: walktune library studies/speed_library.yaml --workers 2 --work-dir results/libtime
        --out-dir results/libtime/speeds --no-progress
      refiner:
        values: {k_d2@1: 971.8526032488435, b_d2@1: 407.6827562966241, th_l@1: 75.51660267706723, k_d2@2: 24.050592679716118,
          th_l@2: 109.80705103133278, k_d2@3: 65.79699984524837, k_d3@1: 20.868216034935603, b_d3@3: 1.9284473328480545,
          k_d4@1: 5.076932076357514, k_d4@2: 13.748788188963086, b_d4@1: 11.307416869807826, b_d4@2: 21.764341359694743,
          th_a@3: 8.750962681029215, th_b: 81.64281548490194, k_d1: 508.53814325456386, b_d1: 44.532876204873844}
        summary: 'IPOPT Maximum_Iterations_Exceeded after 32 iterations; verified round 8, iterate 2:
          cot_positive 0.1472 at 0.5925 m/s (from fig4)'
        info: {ipopt_status: Maximum_Iterations_Exceeded, iterations: 32, seconds: 109.67119581400038,
          nlp_start_cot: 0.16426451751364063, nlp_cot: 0.15902036874576828, candidate: 'round 8, iterate
            2', floquet_max_nlp: 0.07281131325923078, cpu_seconds: 79.85541592899989, sim_cot_positive: 0.14719749268746737,
          sim_speed: 0.5925218069351569}
      accepted: false
      figures:
        per_start:
          fig4: {status: walking, speed: 0.5926452104103779, cot_positive: 0.14734496790030543, cot_elements: 0.16835312532591215,
            double_support: 0.1794896119928376, peak_torque: 299.23387534026455}
          fig5: {status: walking, speed: 0.5893593913858622, cot_positive: 0.15660420106427295, cot_elements: 0.17620944932036145,
            double_support: 0.16895149987402647, peak_torque: 299.19983267217856}
          fig6: {status: walking, speed: 0.5887591532936612, cot_positive: 0.15792782581411852, cot_elements: 0.17826780022964106,
            double_support: 0.1723212417464083, peak_torque: 306.1909308368275}
        walked: true
        speed: 0.5902545850299671
        cot_positive: 0.15395899825956563
        cot_elements: 0.17427679162530488
        double_support: 0.17358745120442412
        peak_torque: 306.1909308368275
        floquet_max: 0.07284163839703842
        push_forward: 190.625
        push_backward: 65.625
      checks:
      - name: cost
        passed: false
        summary: cot_positive 0.1540 against the entry's 0.1537 (must be lower)
        figures: {cot: 0.15395899825956563, entry: 0.1536779172127795}
      reason: 'rejected: cost: cot_positive 0.1540 against the entry''s 0.1537 (must be lower)'
