# The study the tuning tests run on the fake rollout (walktune.testing.fake): the quick start as it was
# before it tuned around tuned_efficient from three starts (TPE over k_d2@1, th_l@1, th_b around Table II, one
# fig4 scenario, two constraints), kept here so that those tests do not change with the quick start.
name: quickstart
description: TPE over k_d2@1, th_l@1, th_b around Table II; min cot_positive at 0.81 m/s from fig4
base_gains: table2                        # the packaged Table II
actuation: joints
seed: 1
n_trials: 48
sampler: {name: tpe, n_startup_trials: 12}
space:
  k_d2@1: {low: 500, high: 950}     # N m/rad (Table II: 700)
  th_l@1: {low: 62, high: 74}       # deg     (Table II: 68)
  th_b:   {low: 84, high: 91}       # deg     (Table II: 87.5)
scenarios:
  - {initial: fig4, duration: 8}
objectives:
  - minimize: cot
constraints:
  target_speed: {value: 0.81, tol: 0.05}   # m/s; the fig4 speed of the paper
  survival_time: {min: 1.0}                # walk the whole 8 s
