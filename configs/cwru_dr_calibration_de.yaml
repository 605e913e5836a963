# frbd calibration fragment: merge into a sweep config with
#   frbd sweep CONFIG --calibration THIS.yaml --out DIR   (or `calibration: THIS.yaml` in CONFIG)
# written by: frbd calibrate ../shared/data/cwru/97.mat --channel DE --target-fs 12000 --part 0 0.5 --randomise --out configs/cwru_dr_calibration_de.yaml
calibration:
  fs_hz: 12000.0
  background_rms_m_s2: 0.68445
  reference_response_rms_m_s2: 128.06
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
  - recording_id: cwru/97/DE
    file: 97.mat
    sha256: 16bf48babcf1c7ac224bc1a81cd9eafdb27e42d5cf559761907e067e8eeadf3c
    fault_type: normal
    speed_rpm: 1796.0
    fs_hz: 48000.0
    rms_m_s2: 0.6844452455982722
    part:
    - 0.0
    - 0.5
  skipped: []
  notes: []
sensor:
  noise_std_m_s2: 0.68445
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
  - -18.88
  - -23.73
  - -4.48
  - -8.4
  - -6.08
  - -5.73
  - -1.2
  - -3.03
  - -0.18
  - 0.0
  - -0.68
  - -2.82
  - -9.85
  - -9.92
  - -11.81
  - -5.9
  - -9.33
  - -10.37
  - -11.43
  - -13.7
  - -9.16
  - -12.75
  - -9.78
  - -11.17
  - -9.31
  - -8.73
  - -15.36
  - -15.01
  - -14.54
  - -13.59
  - -9.81
  - -9.62
  - -12.93
  - -12.91
  - -14.94
  - -11.88
  - -8.99
  - -11.07
  - -9.13
  - -6.44
  - -4.74
  - -5.38
  - -3.03
  - -1.17
  - -3.14
  - -3.54
  - -6.94
  - -6.5
  - -6.07
  - -5.11
  - -5.35
  - -1.51
  - -0.38
  - -4.14
  - -5.34
  - -8.01
  - -6.45
  - -7.91
  - -7.47
  - -6.36
  - -4.68
  - -4.77
  - -5.94
  - -4.59
  - -2.51
  - -1.87
  - -2.96
  - -3.88
  - -3.18
  - -4.57
  - -3.45
  - -7.39
  - -5.49
  - -7.93
  - -10.89
  - -12.69
  - -12.19
  - -14.73
  - -15.93
  - -15.62
  - -13.98
  - -11.53
  - -8.8
  - -10.73
  - -11.09
  - -11.61
  - -10.94
  - -11.24
  - -12.46
  - -13.69
  - -16.93
  - -18.45
  - -18.88
  - -17.82
  - -15.97
  - -17.1
  resonances_hz:
  - 2718.8
  - 3281.2
  - 4093.8
  damping_ratios:
  - 0.042185
  - 0.021735
  - 0.057765
  weights:
  - 0.79156
  - 0.44686
  - 1.0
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
    low: 0.0026787
    high: 0.053448
    scale: log
  noise_std_m_s2:
    low: 0.57037
    high: 0.82133
    scale: log
  sensor.resonances_hz.0:
    low: 2175.0
    high: 3398.4
    scale: log
  sensor.resonances_hz.1:
    low: 2625.0
    high: 4101.6
    scale: log
  sensor.resonances_hz.2:
    low: 3275.0
    high: 5117.2
    scale: log
  sensor.damping_ratios.0:
    low: 0.021092
    high: 0.08437
    scale: log
  sensor.damping_ratios.1:
    low: 0.010867
    high: 0.043469
    scale: log
  sensor.damping_ratios.2:
    low: 0.028883
    high: 0.11553
    scale: log
  sensor.weights.0:
    low: 0.39578
    high: 1.5831
    scale: log
  sensor.weights.1:
    low: 0.22343
    high: 0.89373
    scale: log
  sensor.weights.2:
    low: 0.5
    high: 2.0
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
