# The benchmark of issue 5 on the CWRU drive-end records: every classifier trained on simulations
# only (sim_to_real) and on real recordings without leakage (fault_size_split, load_split,
# recording_split), the sim-trained ones under added white noise (noise_snr_<dB>), and the
# feature models trained on the paper's four model variants (ablation_<races>_<lubrication>).
#   frbd benchmark configs/benchmark_cwru.yaml --report out/benchmark            # ~15 min, 2 cores
#   frbd benchmark configs/benchmark_cwru.yaml --report out/quick --quick        # < 90 s
# Paths are relative to this file's folder. The simulated corpora are cached in REPORT/sims
# (or `cache:`) and reused on a rerun when the config, the frbd code and the checksums match.
# No real data trains any sim_to_real model: the calibration reads only the healthy 97.mat.
name: benchmark_cwru
description: >-
  CWRU drive-end 6205-2RS at 12 kHz: 60 fault records (0.007-0.028 in, loads 0-3 hp) and the
  normal record 97.mat resampled from 48 kHz; 1 s windows.
dataset: cwru
root: ../../shared/data/cwru       # = ../shared/data/cwru from the repository root; --data overrides
records: null                      # null: the 60 drive-end 12 kHz fault records + the normal record(s)
window_s: 1.0
resample_hz: 12000
seed: 0
classifiers:                       # name: parameters (classify.models defaults otherwise)
  rules: {}
  tree: {}
  logistic: {}
  forest: {n_estimators: 200}
  svm: {}
  cnn_raw: {max_epochs: 12, patience: 3}
  cnn_envelope: {max_epochs: 12, patience: 3}
sim_to_real:
  config: cwru_rig.yaml              # cwru_like + wave-spring axial preload + ball spin slip
  calibration: cwru_calibration.yaml # `frbd calibrate 97.mat --target-fs 12000`: the healthy record only
  set: {}                            # sweep overrides, as `frbd sweep --set`: {path: value}
  uncalibrated: [tree, logistic, forest, svm]   # also trained on cwru_rig without the calibration
ablation:                          # the corpus of sim_to_real (same calibration and set) in each variant
  variants: [rigid_dry, rigid_grease, flexible_dry, flexible_grease]
  classifiers: [tree, logistic, forest, svm]
splits:
  fault_size: {sizes_mm: null}     # leave one size out; null: every size (0.1778, 0.3556, 0.5334, 0.7112)
  load: {train_loads_hp: [0, 1], test_loads_hp: [2, 3]}
  recording: {folds: 4}            # stratified grouped k-fold over bearing_id
noise:
  snr_db: [10, 5, 0, -5]
  seed: 0
cache: null                        # null: REPORT/sims
workers: null                      # simulation processes (null: all cores)
quick:                             # --quick: what changes (must finish in < 90 s)
  # IR, ball and OR@6 at 0.007, 0.014 and 0.021 in, loads 1 and 2 hp, and the normal record
  records: [97, 106, 107, 119, 120, 131, 132, 170, 171, 186, 187, 198, 199, 210, 211, 223, 224, 235, 236]
  max_duration_s: 5                # seconds of each record (97.mat has 5 s)
  set: {replicates: 1, sweep.0.samples: 6, sweep.1.samples: 6, sweep.2.samples: 6, sweep.3.samples: 6}
  classifiers:
    forest: {n_estimators: 30}
    cnn_raw: {max_epochs: 1}
    cnn_envelope: {max_epochs: 1}
  recording_folds: 3
  snr_db: [10, 5, 0, -5]
