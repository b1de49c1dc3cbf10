# Warm start of the speed library's 0.81 m/s study (studies/speed_library.yaml, per_speed 0.81):
# trial 39 of the previous build's 0.81 study (speed_library_base.yaml + pycma): cot_positive 0.1740,
# push margins 394 / 444 N (fwd / bwd, fig4 gait), but 88/100 of the check's model-error draws walked.
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_start_v0.81
description: warm start of the library study at 0.81 m/s (previous build, trial 39)
th_b: 82.73894194360663
states:
  1: {k_d1: 370.372873465125, k_d2: 859.4138974954815, k_d3: 26.76096968599608, k_d4: 9.821612558696389,
    b_d1: 50.96844390441559, b_d2: 314.46479667347376, b_d3: 5, b_d4: 6.6144800704513145, th_l: 72.4557711655823,
    th_a: 0}
  2: {k_d1: 370.372873465125, k_d2: 33.07054137509881, k_d3: 30, k_d4: 13.190578554544787, b_d1: 50.96844390441559,
    b_d2: 1, b_d3: 5, b_d4: 13.310161769749614, th_l: 112.05844019170127, th_a: 0}
  3: {k_d1: 370.372873465125, k_d2: 67.14248372034523, k_d3: 0, k_d4: 5, b_d1: 50.96844390441559, b_d2: 1,
    b_d3: 1.208671879476824, b_d4: 1, th_l: 122, th_a: 6.592156075610866}
  4: {k_d1: 370.372873465125, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 50.96844390441559, b_d2: 0, b_d3: 5, b_d4: 1,
    th_l: null, th_a: 0}
