# The speed library of walktune: for each target speed, the gains
# of minimum cot_positive in `joints` (eq. (15) torques at the six joints, a
# ground that cannot pull) that
#   - walk 10 s from fig4, fig5 and fig6 within +-0.03 m/s of the target
#     (study constraint on the mean, each start checked again before export);
#   - hold floquet_max <= 0.8 (study constraint: a stable limit cycle);
#   - recover from the six +-200 N, 0.2 s pushes of Fig. 11 (verified);
#   - keep walking under the paper's 10 % model error in >= 90 of 100 seeded
#     draws (Fig. 12; verified, with early stop). The study screens for it:
#     its constraint model_error (walktune.tuning.model_error_score) asks all
#     20 draws of another seed (1) to walk 6 s from fig4, so the 100-draw check
#     (seed 0) is run on draws the search has never seen. That screen's draws hold
#     none of the hard draws (three 0.81 gaits walked 20/20 there, 82-88/100 in the
#     check), so 0.81 m/s (per_speed) screens on 60 draws of 10 s, at most 3 falls.
# One pycma study per speed, 0.81 m/s first, with a small step, then outwards,
# each speed from its neighbour's result, run on (max_trials) while nothing verifies. 0.81 starts from speed_library_start_v0.81.yaml
# (trial 39 of the previous build's 0.81 study, itself started from
# speed_library_base.yaml: configs/gains/tuned_efficient.yaml, the CMA-ES best
# at 0.81 m/s, with half its stance ankle damping b_d4@1) and asks both push
# margins >= 370 N, to dominate Table II's best joints gait. Only verified
# entries are exported, to configs/gains/speeds/vX.XX.yaml.
#
# Run (both cores; it resumes where it stopped, --timeout S bounds the run):
#   walktune library studies/speed_library.yaml --workers 2
#   walktune library studies/speed_library.yaml --report
name: speed_library
description: pycma per speed; min cot_positive in joints, walking from fig4/5/6 at the target +- 0.03 m/s, floquet_max <= 0.8
base_gains: speed_library_base.yaml               # relative to this file's folder
actuation: joints
seed: 2010
speeds: [0.6, 0.7, 0.8, 0.81, 0.9, 1.0, 1.1, 1.2]   # m/s
first_speed: 0.81
speed_tol: 0.03                                      # m/s
trials_per_speed: 80                                 # first speed, or a speed started from a neighbour's best trial
trials_from_entry: 60                                # a speed started from its neighbour's verified entry
max_trials: 240                                      # a speed whose checks verify no candidate runs on, its trial
                                                     # count more at a time (10 more candidates checked each round),
                                                     # up to 240 (a plain build without it left 0.90 with one
                                                     # feasible trial, failing the model error, and 1.00 with none)
work_dir: results/library                            # relative to the working directory
out_dir: ../configs/gains/speeds                     # relative to this file's folder
# sigma0: initial step in the unit box (small: a warm start), popsize:
# candidates per generation (evaluated by the --workers processes).
sampler: {name: pycma, sigma0: 0.06, popsize: 10}
per_speed:                                     # the first speed starts at a verified-quality gait: a smaller step
  0.81:                                        # to dominate Table II's fig5 joints gait (cot 0.1845, push
    sampler: {sigma0: 0.03}                    # margins 366 / 297 N, 65/100 draws): both margins >= 370 N
    trials: 60                                 # in the study and before the checks, and a model-error screen
    candidates: 15                             # that predicts the check: 60 draws of seed 1, 10 s, at most
    min_push_margin: 370                       # 3 falls (the shared 20 x 6 s one holds none of the hard draws)
    base_gains: speed_library_start_v0.81.yaml
    constraints:
      push_margin: {min: 370}                  # N, the smaller of forward / backward (fig4 gait)
      model_error: {min: 0.95, draws: 60, seed: 1, duration: 10, early_stop: true}
  0.6: {trials: 85}                            # the ends of the range: more trials (cut from 100 to 85 at the deadline; last build: none feasible
  1.1: {trials: 100}                           # at 0.6 or 1.2 - slow gaits with a heel bounce have no
  1.2: {trials: 80}                            # period-1 fixed point, the best 1.2 trial walked 1.161-1.168)
space:                                         # base value in brackets
  k_d2@1: {low: 400, high: 1400}               # N m/rad  stance hip stiffness [831]
  b_d2@1: {low: 100, high: 600, log: true}     # N m s/rad stance hip damping [300]
  th_l@1: {low: 60, high: 80}                  # deg  stance thigh attraction [71.7]
  k_d2@2: {low: 20, high: 250, log: true}      # N m/rad  heel-off hip stiffness [40.6]
  th_l@2: {low: 105, high: 134}                # deg  heel-off / swing thigh attraction [111.6]
  k_d2@3: {low: 20, high: 250, log: true}      # N m/rad  swing hip stiffness [68]
  k_d3@1: {low: 10, high: 90, log: true}       # N m/rad  stance knee stiffness [24.7]
  b_d3@3: {low: 0.3, high: 5, log: true}       # N m s/rad swing knee damping [1.26]
  k_d4@1: {low: 5, high: 60, log: true}        # N m/rad  stance ankle stiffness [8.65]
  k_d4@2: {low: 5, high: 60, log: true}        # N m/rad  heel-off ankle stiffness [12.0]
  b_d4@1: {low: 2, high: 30, log: true}        # N m s/rad stance ankle damping [7.5]
  b_d4@2: {low: 2, high: 30, log: true}        # N m s/rad heel-off ankle damping [15]
  th_a@3: {low: 0, high: 20}                   # deg  swing ankle attraction [5.9]
  th_b:   {low: 78, high: 92}                  # deg  torso attraction [82.5]
  k_d1:   {low: 150, high: 1500, log: true}    # N m/rad  torso stiffness, every state [400]
  b_d1:   {low: 15, high: 250, log: true}      # N m s/rad torso damping, every state [50]
scenarios:
  - {initial: fig4, duration: 10}
  - {initial: fig5, duration: 10}
  - {initial: fig6, duration: 10}
objectives:
  - minimize: cot
constraints:                                   # the library adds target_speed: {value: V, tol: speed_tol}
  survival_time: {min: 1.0}                    # every start walks the whole 10 s
  floquet_max: {max: 0.8}                      # spectral radius of the stride map at its fixed point
  model_error: {min: 1.0}                      # all 20 screening draws of the Fig. 12 model error walk
refine:                                        # each exported entry refined by `walktune optimize` (IPOPT on the
  rounds: 8                                    # periodic gait), kept only if cheaper and it passes every check
  max_iter: 4                                  # IPOPT iterations per round
  space: study                                 # the gains of space: above, each within a trust region
  trust: 0.2                                   # +-20 % of the entry's value (within space:'s bounds)
  trust_deg: 3                                 # angles +-3 deg
  speed_tol: 0.02                              # m/s: the optimiser's band (inside speed_tol's 0.03, which it checks)
verify:
  candidates: 10                               # best feasible trials checked per speed, best cot first
  pushes: {force: 200, duration: 0.2, sim_duration: 25, window: 10}   # N, s, s, s (Fig. 11)
  model_error: {draws: 100, sigma: 0.1, seed: 0, walked_min: 90, duration: 10, initial: fig4}   # Fig. 12
