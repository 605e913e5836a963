# Domain-randomised CWRU-like training set (issue 12): what a new machine with this bearing may
# have, instead of ranges tuned to the CWRU fault records. Used by configs/benchmark_cwru.yaml for
# both targets (drive end 6205-2RS as written; fan end with `set: {bearing: 6203-2RS}`), merged
# with the target's calibration fragment, which replaces the sensor's transfer path and noise and
# adds the randomised transfer-path axes (frbd calibrate --randomise: resonance frequencies
# x/1.25..x1.25, damping ratios and weights x/2..x2 around the fit of the healthy record) and the
# gain (fault -6..+20 dB re background) and noise-level (x/1.2..x1.2) axes, and the background
# spectrum's shape around the measured one: a tilt of -1.5..+1.5 dB/octave above 1 kHz and a smooth
# ripple of -3..+3 dB at one knot per octave (frbd_data.calibration.RANDOMISE_BACKGROUND: the two
# accelerometers of the healthy record's first half differ by 1.4 dB/octave in slope above 1 kHz
# and by 1.73 dB std in octave-smoothed shape, the std of a uniform -3..+3 dB; no fault record).
#   frbd sweep configs/cwru_dr.yaml --calibration configs/cwru_calibration.yaml --out sims/dr
#
# How each range was chosen (physics, the bearing catalogue and the healthy record only; no fault
# record was looked at to set any of them):
#  * speed_rpm 1700-1800: the operating speed is known on a machine (it is in every record's
#    metadata and each window is analysed at its own speed); this is an induction motor's
#    nominal 1800 rpm synchronous speed less 0-5.5 % slip.
#  * load_n 0-200 N: the radial load of a bearing on a small motor is the rotor's weight share
#    plus belt/coupling misalignment, unknown: from unloaded to about 3 % of the 6205's C0 (7.8 kN).
#  * axial_load_n 0-400 N: an electric motor may carry a wave-spring preload or none; SKF's
#    recommended minimum axial preload for deep-groove bearings is k*d with k = 5-10 N/mm
#    (d = 25 mm: 125-250 N; 17 mm: 85-170 N); 0-400 N spans none to well above it.
#  * slip 0-0.03: cage slip of a lightly loaded ball bearing is 0-3 % (Harris & Kotzalas).
#  * ball_spin_slip 0-0.5: the spin speed of a damaged ball is not kinematic; the whole range the
#    model allows up to half the nominal spin (ModelOptions.ball_spin_slip), i.e. no assumption.
#  * length_mm 0.15-1.0, edge_radius_mm 0.03-0.07: incipient spalls (0.15 mm) to about one
#    contact width of a ~7-8 mm ball (1 mm); edge radius below half the smallest length.
#  * depth_mm 0.28 (fixed): the drop into a spall is capped by the geometry for these lengths.
#  * angle_deg of an outer-race defect 0-360 uniform: a new machine's stationary fault may sit
#    anywhere around the race, not only at CWRU's 3, 6 and 12 o'clock.
#  * 100 signals per class and one replicate (400 in all), seeded by the benchmark's seed: a
#    corpus per seed for the seed statistics within the benchmark's 30-minute budget.
name: cwru_dr
description: >-
  Domain-randomised CWRU-like simulated training set: deep-groove bearing at 12 kHz, normal /
  inner / outer (any angle) / ball faults of 0.15-1.0 mm at 1700-1800 rpm, radial load 0-200 N,
  axial preload 0-400 N, cage slip 0-3 %, ball spin slip 0-50 %.
bearing: 6205-2RS
duration_s: 1.0
fs_hz: 12000
seed: 0
replicates: 1
defect:
  depth_mm: 0.28
sensor:
  angle_deg: 180            # 12 o'clock (both CWRU accelerometers; the calibration keeps it)
sweep:
  - name: normal
    method: lhs
    samples: 100
    axes: &operating
      location: [none]
      speed_rpm: {low: 1700, high: 1800}
      load_n: {low: 0, high: 200}
      axial_load_n: {low: 0, high: 400}
      slip: {low: 0.0, high: 0.03}
      noise_std_m_s2: {low: 0.2, high: 2.0, scale: log}      # replaced by the calibration's
      resonance_hz: {low: 1500, high: 5000, scale: log}      # replaced by the calibration's
  - name: inner
    method: lhs
    samples: 100
    axes:
      <<: *operating
      location: [inner]
      length_mm: {low: 0.15, high: 1.0}
      edge_radius_mm: {low: 0.03, high: 0.07}
      angle_deg: {low: 0, high: 360}
  - name: outer
    method: lhs
    samples: 100
    axes:
      <<: *operating
      location: [outer]
      length_mm: {low: 0.15, high: 1.0}
      edge_radius_mm: {low: 0.03, high: 0.07}
      angle_deg: {low: 0, high: 360}
  - name: ball
    method: lhs
    samples: 100
    axes:
      <<: *operating
      location: [ball]
      length_mm: {low: 0.15, high: 1.0}
      edge_radius_mm: {low: 0.03, high: 0.07}
      angle_deg: {low: 0, high: 360}
      ball_index: {choices: [0, 1, 2, 3, 4, 5, 6, 7]}       # 8 balls on the 6203, 9 on the 6205
      ball_spin_slip: {low: 0.0, high: 0.5}
