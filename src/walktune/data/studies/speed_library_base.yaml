# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: speed_library_base
description: tuned_efficient.yaml with half its stance ankle damping (b_d4@1 15 -> 7.5)
th_b: 82.4653360617171
states:
  1: {k_d1: 400, k_d2: 831.1912125847498, k_d3: 24.689458342997565, k_d4: 8.651388211213648, b_d1: 50,
    b_d2: 299.6391164976482, b_d3: 5, b_d4: 7.5, th_l: 71.70223987439878, th_a: 0}
  2: {k_d1: 400, k_d2: 40.56011916865029, k_d3: 30, k_d4: 12.04889420949381, b_d1: 50, b_d2: 1, b_d3: 5,
    b_d4: 15, th_l: 111.64111238487297, th_a: 0}
  3: {k_d1: 400, k_d2: 68.02343565837913, k_d3: 0, k_d4: 5, b_d1: 50, b_d2: 1, b_d3: 1.2640452061142726,
    b_d4: 1, th_l: 122, th_a: 5.9333019666242635}
  4: {k_d1: 400, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 50, b_d2: 0, b_d3: 5, b_d4: 1, th_l: null, th_a: 0}
provenance:
  derived_from: configs/gains/tuned_efficient.yaml
  changed:
    b_d4@1: [15, 7.5]
  why: 'measured (walktune.library.verify measure and checks): 0.7998 m/s, cot_positive 0.1735 (tuned_efficient
    0.1864), floquet_max 0.120, push margins 378 / 450 N, 6/6 pushes; model error: stopped at 38 of 49
    draws (not an entry itself)'
