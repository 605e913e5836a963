# A run-to-failure series like XJTU-SY's: an outer-race spall of the SKF 6205-2RS grows with
# machine time from an incipient 0.18 mm to 2 mm (the end of life) by the exponential law
# L(t) = L0 exp(t / tau); one snapshot of 1.28 s at 25.6 kHz every 10 minutes, 100 snapshots
# (16.5 h of machine time). Each row has time_s (machine time), rul_s (end of life - time_s),
# run_id, fault_size_mm and the spall's length and depth (docs/sweeps.md, "Run-to-failure series").
#   frbd sweep configs/run_to_failure.yaml --out data/sims/run_to_failure
name: run_to_failure
description: >-
  Run to failure of an outer-race spall of the SKF 6205-2RS growing exponentially from 0.18 to
  2 mm in 16.5 h: 100 snapshots of 1.28 s at 25.6 kHz, one every 10 minutes (XJTU-SY's sampling).
bearing: 6205-2RS
duration_s: 1.28
fs_hz: 25600
seed: 0
operating:
  speed_rpm: 2100          # XJTU-SY's first condition, 35 Hz
  load_n: 500              # moderate: 3 % of the 6205's dynamic rating (SKF: C = 14.8 kN)
defect:
  location: outer
  angle_deg: 0             # at the load-zone centre
  depth_mm: 0.1            # the initial depth (growth.initial_depth_mm defaults to it)
  edge_radius_mm: 0.05     # at most half the initial length
sensor:
  angle_deg: 180           # 12 o'clock
run_to_failure:
  snapshots: 100
  interval_s: 600          # 10 minutes of machine time between snapshots
  life_s: null             # end of life at the last snapshot: 99 x 600 s = 59,400 s
  growth:
    law: exponential
    initial_length_mm: 0.18
    final_length_mm: 2.0
    final_depth_mm: 0.3
sweep:
  name: outer
