# The optimiser's `--space all` (every nonzero Table II entry within 0.25-4x its value, angles +-15 deg),
# as it is for configs/gains/optimized_joints.yaml, with the three bounds that hold that result widened
# (to show where the refinement stops): th_a@2 -15 -> -25 deg, th_l@2 107 -> 97 deg, k_d4@2 80 -> 160 N m/rad.
# Used by:
#   walktune optimize --gains configs/gains/optimized_joints.yaml --space studies/optimize_relaxed_state2_space.yaml
#     --actuation joints --speed 0.81 --speed-tol 0.02 --max-iter 12 --rounds 4 --verify-initials fig5,fig6
#     --out results/relax/relaxed.yaml
# Flat gain names and units as in Gains.get: N m/rad, N m s/rad, degrees.
space:
  th_b: {low: 72.5, high: 102.5}
  k_d1: {low: 100, high: 1600}
  b_d1: {low: 12.5, high: 200}
  k_d2@1: {low: 175, high: 2800}
  k_d3@1: {low: 7.5, high: 120}
  k_d4@1: {low: 5, high: 80}
  b_d2@1: {low: 75, high: 1200}
  b_d3@1: {low: 1.25, high: 20}
  b_d4@1: {low: 3.75, high: 60}
  th_l@1: {low: 53, high: 83}
  th_a@1: {low: -15, high: 15}
  k_d2@2: {low: 17.5, high: 280}
  k_d3@2: {low: 7.5, high: 120}
  k_d4@2: {low: 5, high: 160}
  b_d2@2: {low: 0.25, high: 4}
  b_d3@2: {low: 1.25, high: 20}
  b_d4@2: {low: 3.75, high: 60}
  th_l@2: {low: 97, high: 137}
  th_a@2: {low: -25, high: 15}
  k_d2@3: {low: 17.5, high: 280}
  k_d4@3: {low: 1.25, high: 20}
  b_d2@3: {low: 0.25, high: 4}
  b_d3@3: {low: 0.25, high: 4}
  b_d4@3: {low: 0.25, high: 4}
  th_l@3: {low: 107, high: 137}
  th_a@3: {low: -5, high: 25}
  k_d3@4: {low: 7.5, high: 120}
  k_d4@4: {low: 1.25, high: 20}
  b_d3@4: {low: 1.25, high: 20}
  b_d4@4: {low: 0.25, high: 4}
  th_a@4: {low: -15, high: 15}
