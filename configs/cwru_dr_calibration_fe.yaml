# frbd calibration fragment: merge into a sweep config with
#   frbd sweep CONFIG --calibration THIS.yaml --out DIR   (or `calibration: THIS.yaml` in CONFIG)
# written by: frbd calibrate ../shared/data/cwru/97.mat --channel FE --target-fs 12000 --part 0 0.5 --randomise --out configs/cwru_dr_calibration_fe.yaml
calibration:
  fs_hz: 12000.0
  background_rms_m_s2: 0.73507
  reference_response_rms_m_s2: 288.29
  fault_to_background_db:
  - -6.0
  - 20.0
  part:
  - 0.0
  - 0.5
  randomise:
    resonances_hz: 1.25
    damping_ratios: 2.0
    weights: 2.0
  randomise_background:
    noise_tilt_db_per_octave: 1.5
    noise_ripple_db: 3.0
  sources:
  - recording_id: cwru/97/FE
    file: 97.mat
    sha256: 16bf48babcf1c7ac224bc1a81cd9eafdb27e42d5cf559761907e067e8eeadf3c
    fault_type: normal
    speed_rpm: 1796.0
    fs_hz: 48000.0
    rms_m_s2: 0.7350652095439961
    part:
    - 0.0
    - 0.5
  skipped: []
  notes: []
sensor:
  noise_std_m_s2: 0.73507
  noise_shape_hz:
  - 31.25
  - 93.75
  - 156.25
  - 218.75
  - 281.25
  - 343.75
  - 406.25
  - 468.75
  - 531.25
  - 593.75
  - 656.25
  - 718.75
  - 781.25
  - 843.75
  - 906.25
  - 968.75
  - 1031.2
  - 1093.8
  - 1156.2
  - 1218.8
  - 1281.2
  - 1343.8
  - 1406.2
  - 1468.8
  - 1531.2
  - 1593.8
  - 1656.2
  - 1718.8
  - 1781.2
  - 1843.8
  - 1906.2
  - 1968.8
  - 2031.2
  - 2093.8
  - 2156.2
  - 2218.8
  - 2281.2
  - 2343.8
  - 2406.2
  - 2468.8
  - 2531.2
  - 2593.8
  - 2656.2
  - 2718.8
  - 2781.2
  - 2843.8
  - 2906.2
  - 2968.8
  - 3031.2
  - 3093.8
  - 3156.2
  - 3218.8
  - 3281.2
  - 3343.8
  - 3406.2
  - 3468.8
  - 3531.2
  - 3593.8
  - 3656.2
  - 3718.8
  - 3781.2
  - 3843.8
  - 3906.2
  - 3968.8
  - 4031.2
  - 4093.8
  - 4156.2
  - 4218.8
  - 4281.2
  - 4343.8
  - 4406.2
  - 4468.8
  - 4531.2
  - 4593.8
  - 4656.2
  - 4718.8
  - 4781.2
  - 4843.8
  - 4906.2
  - 4968.8
  - 5031.2
  - 5093.8
  - 5156.2
  - 5218.8
  - 5281.2
  - 5343.8
  - 5406.2
  - 5468.8
  - 5531.2
  - 5593.8
  - 5656.2
  - 5718.8
  - 5781.2
  - 5843.8
  - 5906.2
  - 5968.8
  noise_shape_db:
  - -21.29
  - -26.78
  - -8.66
  - -15.29
  - -17.64
  - -12.17
  - -6.61
  - -7.64
  - -4.25
  - -1.15
  - -6.56
  - -12.47
  - -7.59
  - 0.0
  - -4.5
  - -6.23
  - -7.66
  - -9.03
  - -13.81
  - -20.58
  - -20.01
  - -26.46
  - -20.03
  - -17.09
  - -19.89
  - -23.31
  - -20.65
  - -21.66
  - -16.02
  - -18.24
  - -14.13
  - -8.87
  - -8.12
  - -10.22
  - -10.76
  - -13.1
  - -16.87
  - -19.46
  - -16.28
  - -12.03
  - -7.94
  - -10.31
  - -16.56
  - -19.1
  - -21.18
  - -16.07
  - -13.77
  - -13.28
  - -14.39
  - -13.83
  - -16.27
  - -7.48
  - -8.08
  - -7.51
  - -6.46
  - -10.83
  - -12.4
  - -15.64
  - -18.58
  - -15.33
  - -10.33
  - -6.59
  - -5.06
  - -1.92
  - -0.01
  - -6.84
  - -6.06
  - -8.41
  - -7.17
  - -7.97
  - -4.43
  - -7.26
  - -7.27
  - -7.78
  - -9.46
  - -10.38
  - -9.8
  - -10.22
  - -14.31
  - -15.71
  - -14.95
  - -13.47
  - -12.11
  - -7.32
  - -10.01
  - -18.05
  - -21.86
  - -24.99
  - -23.96
  - -22.97
  - -22.91
  - -20.85
  - -20.84
  - -20.76
  - -17.95
  - -21.76
  resonances_hz:
  - 3406.2
  - 4031.2
  - 4406.2
  damping_ratios:
  - 0.035882
  - 0.013854
  - 0.022375
  weights:
  - 1.0
  - 0.81091
  - 0.7878
  noise_tilt_from_hz: 1000.0
  noise_ripple_db:
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
axes:
  gain:
    low: 0.0012779
    high: 0.025498
    scale: log
  noise_std_m_s2:
    low: 0.61255
    high: 0.88208
    scale: log
  sensor.resonances_hz.0:
    low: 2725.0
    high: 4257.8
    scale: log
  sensor.resonances_hz.1:
    low: 3225.0
    high: 5039.1
    scale: log
  sensor.resonances_hz.2:
    low: 3525.0
    high: 5507.8
    scale: log
  sensor.damping_ratios.0:
    low: 0.017941
    high: 0.071764
    scale: log
  sensor.damping_ratios.1:
    low: 0.0069271
    high: 0.027708
    scale: log
  sensor.damping_ratios.2:
    low: 0.011187
    high: 0.04475
    scale: log
  sensor.weights.0:
    low: 0.5
    high: 2.0
    scale: log
  sensor.weights.1:
    low: 0.40546
    high: 1.6218
    scale: log
  sensor.weights.2:
    low: 0.3939
    high: 1.5756
    scale: log
  sensor.noise_tilt_db_per_octave:
    low: -1.5
    high: 1.5
  sensor.noise_ripple_db.0:
    low: -3.0
    high: 3.0
  sensor.noise_ripple_db.1:
    low: -3.0
    high: 3.0
  sensor.noise_ripple_db.2:
    low: -3.0
    high: 3.0
  sensor.noise_ripple_db.3:
    low: -3.0
    high: 3.0
  sensor.noise_ripple_db.4:
    low: -3.0
    high: 3.0
  sensor.noise_ripple_db.5:
    low: -3.0
    high: 3.0
  sensor.noise_ripple_db.6:
    low: -3.0
    high: 3.0
  sensor.noise_ripple_db.7:
    low: -3.0
    high: 3.0
  sensor.noise_ripple_db.8:
    low: -3.0
    high: 3.0
drop_axes:
- resonance_hz
- noise_std_m_s2
- gain
