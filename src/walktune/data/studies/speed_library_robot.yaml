# The speed library under the human_scale robot profile (configs/robots/human_scale.yaml:
# peak torques hip 113, knee 113, ankle 180 N m with a torque-speed line, rotor
# inertia, joint friction, copper losses): for each target speed, the gains of
# minimum cot_positive in `joints` under the profile that
#   - walk 10 s from fig4, fig5 and fig6 within +-0.03 m/s of the target;
#   - hold floquet_max <= 0.8 (the stride map's fixed point under the profile);
#   - keep walking on rough ground, sigma 10 mm (the `rough` family scenario:
#     4 episodes of at most 25 steps on their own terrain draws, fall_rate <= 0.02);
#   - recover from the six +-200 N, 0.2 s pushes of Fig. 11, keep walking under
#     the paper's 10 % model error in >= 90 of 100 draws (Fig. 12), and have an
#     MFPT on rough ground (sigma 10 mm, 20 episodes of at most 100 steps)
#     whose one-sided 95 % lower bound is >= 100 steps (verified, in that order).
# Every stage runs on the profile: the studies (and their family), the
# measured figures (cot_total: cot_positive plus the copper losses and joint
# friction), the pushes, the model-error draws and the MFPT episodes; refine:
# is refused with a profile (`walktune optimize` has no robot actuators).
#
# The first speed, 0.81 m/s, starts from Table II (the only packaged gain set
# that walks under human_scale, from fig5 only: 0.69 m/s, docs/robot.md). A
# 0.81 m/s gait tuned under the profile by its own study, exported to
# configs/gains/speeds_robot/v0.81.yaml, is kept as that speed's entry (a speed
# whose file exists is not rebuilt; `--report` marks it as not built by the
# library) and 0.80 and 0.90 then start from it.
#
# Run (both cores; it resumes where it stopped, --timeout S bounds the run):
#   walktune library studies/speed_library_robot.yaml --workers 2
#   walktune library studies/speed_library_robot.yaml --report
name: speed_library_robot
description: pycma per speed under robot human_scale; min cot_positive in joints, walking from fig4/5/6 at the target +- 0.03 m/s and on rough ground (sigma 10 mm), floquet_max <= 0.8
base_gains: table2                                   # a packaged set; a file is relative to this file's folder
actuation: joints
robot: human_scale                                   # a packaged profile, or a file relative to this file's folder
seed: 2011
speeds: [0.6, 0.7, 0.8, 0.81, 0.9, 1.0, 1.1, 1.2]   # m/s
first_speed: 0.81
speed_tol: 0.03                                      # m/s
trials_per_speed: 80                                 # first speed, or a speed started from a neighbour's best trial
trials_from_entry: 60                                # a speed started from its neighbour's verified entry
max_trials: 240                                      # a speed that verifies nothing runs on, up to 240 trials
work_dir: results/library_robot                      # relative to the working directory
out_dir: ../configs/gains/speeds_robot               # relative to this file's folder
sampler: {name: pycma, sigma0: 0.1, popsize: 10}     # a wider first step than the paper's library: the start is far
space:                                         # Table II's value in brackets
  k_d2@1: {low: 400, high: 1400}               # N m/rad  stance hip stiffness
  b_d2@1: {low: 100, high: 600, log: true}     # N m s/rad stance hip damping
  th_l@1: {low: 60, high: 80}                  # deg  stance thigh attraction
  k_d2@2: {low: 15, high: 250, log: true}      # N m/rad  heel-off hip stiffness
  th_l@2: {low: 98, high: 134}                 # deg  heel-off / swing thigh attraction
  k_d2@3: {low: 20, high: 250, log: true}      # N m/rad  swing hip stiffness
  k_d3@1: {low: 10, high: 90, log: true}       # N m/rad  stance knee stiffness
  b_d3@3: {low: 0.3, high: 5, log: true}       # N m s/rad swing knee damping
  k_d4@1: {low: 3, high: 60, log: true}        # N m/rad  stance ankle stiffness
  k_d4@2: {low: 3, high: 60, log: true}        # N m/rad  heel-off ankle stiffness
  b_d4@1: {low: 2, high: 30, log: true}        # N m s/rad stance ankle damping
  b_d4@2: {low: 2, high: 30, log: true}        # N m s/rad heel-off ankle damping
  th_a@3: {low: 0, high: 35}                   # deg  swing ankle attraction (a high one: the swing toe clears)
  th_b:   {low: 76, high: 92}                  # deg  torso attraction
  k_d1:   {low: 150, high: 1500, log: true}    # N m/rad  torso stiffness, every state
  b_d1:   {low: 15, high: 250, log: true}      # N m s/rad torso damping, every state
scenarios:
  - {initial: fig4, duration: 10}
  - {initial: fig5, duration: 10}
  - {initial: fig6, duration: 10}
  - name: rough                                # its own 10 s flat rollout, and the episodes of its family
    initial: fig4
    duration: 10
    family:                                    # the library's robot: reaches the family's episodes
      episodes: 4                              # from the walking start settled from fig4
      max_steps: 25                            # K
      seed: 0                                  # the common draws of every trial
      terrain: rough:sigma=0.01,corr=0.2       # m: RMS height 10 mm, correlation length 0.2 m
      early_stop: true                         # stop once fall_rate <= 0.02 cannot be met
objectives:
  - minimize: cot
constraints:                                   # the library adds target_speed: {value: V, tol: speed_tol}
  survival_time: {min: 1.0}                    # every start walks the whole 10 s
  floquet_max: {max: 0.8}                      # spectral radius of the stride map at its fixed point
  model_error: {min: 1.0}                      # all 20 screening draws of the Fig. 12 model error walk
  fall_rate: {max: 0.02}                       # falls per attempted step of the rough family
refine: false                                  # refused under a robot profile (`walktune optimize` cannot apply one)
verify:
  candidates: 10                               # best feasible trials checked per speed, best cot first
  pushes: {force: 200, duration: 0.2, sim_duration: 25, window: 10}   # N, s, s, s (Fig. 11)
  model_error: {draws: 100, sigma: 0.1, seed: 0, walked_min: 90, duration: 10, initial: fig4}   # Fig. 12
  mfpt: {episodes: 20, max_steps: 100, terrain: "rough:sigma=0.01,corr=0.2", seed: 0, initial: fig4,
         min_lower95: 100}                     # steps: at most about 11 falls in 2000 steps
