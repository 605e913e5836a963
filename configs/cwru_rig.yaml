# The CWRU drive-end rig as a simulated training set: configs/cwru_like.yaml plus two things the
# CWRU records show and the paper's model leaves out, both physical and neither fitted to a
# fault record:
#  * an axial preload of 50-300 N (electric motors preload their bearings with a wave spring):
#    CWRU's outer-race faults at 3 and 12 o'clock ring as clearly as at 6 o'clock, so the balls
#    are loaded all round, not only in the gravity load zone;
#  * ball spin slip of 0-50 % (ModelOptions.ball_spin_slip): a ball defect's impacts drift off
#    the kinematic 2xBSF, as in the CWRU ball records, most of which show no BSF family.
# Use it with the rig calibration of `frbd calibrate` (configs/cwru_calibration.yaml, from the
# healthy 97.mat only):
#   frbd sweep configs/cwru_rig.yaml --calibration configs/cwru_calibration.yaml --out sims/cwru_rig
# Without the calibration it is the same physics read through the default transfer path.
name: cwru_rig
description: >-
  CWRU rig simulated training set: 6205-2RS drive-end bearing, 12 kHz, normal / inner / outer
  (6, 3, 12 o'clock) / ball faults of 0.18-0.71 mm at 1730-1797 rpm, axial preload 50-300 N,
  ball spin slip 0-50 %.
bearing: 6205-2RS
duration_s: 1.0
fs_hz: 12000
seed: 0
replicates: 2
defect:
  depth_mm: 0.28            # CWRU's EDM depth (0.011 in); the drop is capped by the geometry anyway
sensor:
  angle_deg: 180            # 12 o'clock, as CWRU's DE accelerometer
sweep:
  - name: normal
    method: lhs
    samples: 125
    axes: &operating        # the operating spread, merged into the other blocks (<<: *operating)
      location: [none]
      speed_rpm: {low: 1730, high: 1797}
      load_n: {low: 0, high: 100}
      axial_load_n: {low: 50, high: 300}       # wave-spring preload
      slip: {low: 0.005, high: 0.02}
      noise_std_m_s2: {low: 0.2, high: 2.0, scale: log}
      resonance_hz: {low: 1500, high: 5000, scale: log}
  - name: inner
    method: lhs
    samples: 125
    axes:
      <<: *operating
      location: [inner]
      length_mm: {low: 0.18, high: 0.71}
      edge_radius_mm: {low: 0.05, high: 0.09}
      angle_deg: {low: 0, high: 360}            # initial angle of the rotating defect
  - name: outer
    method: lhs
    samples: 125
    axes:
      <<: *operating
      location: [outer]
      length_mm: {low: 0.18, high: 0.71}
      edge_radius_mm: {low: 0.05, high: 0.09}
      angle_deg: {choices: [0, 90, 180]}        # 6, 3 and 12 o'clock
  - name: ball
    method: lhs
    samples: 125
    axes:
      <<: *operating
      location: [ball]
      length_mm: {low: 0.18, high: 0.71}
      edge_radius_mm: {low: 0.05, high: 0.09}
      angle_deg: {low: 0, high: 360}            # initial spin angle of the defect
      ball_index: {choices: [0, 1, 2, 3, 4, 5, 6, 7, 8]}
      ball_spin_slip: {low: 0.0, high: 0.5}      # spin speed fluctuation of the ball
