# The benchmark of issues 5 and 12 on the CWRU records: every classifier trained on simulations
# only (sim_to_real, per target: drive end and fan end), the same models adapted to the target's
# unlabelled windows (sim_to_real_da), trained on real recordings without leakage
# (fault_size_split, load_split, recording_split), the sim-trained ones under added white noise
# (noise_snr_<dB>), and the feature models trained on the paper's four model variants
# (ablation_<races>_<lubrication>); every trained number is a mean ± std over `seeds`.
#   nice frbd benchmark configs/benchmark_cwru.yaml --report out/benchmark      # <= 30 min, 2 cores
#   frbd benchmark configs/benchmark_cwru.yaml --report out/quick --quick        # < 60 s
# Paths are relative to this file's folder. The simulated corpora are cached in REPORT/sims
# (or `cache:`) and reused on a rerun when the config, the frbd code and the checksums match.
# No real fault data trains or tunes any sim_to_real model: the calibrations read only the first
# half of the healthy 97.mat, whose second half is the normal test record.
name: benchmark_cwru
description: >-
  CWRU at 12 kHz: the drive-end 6205-2RS (60 fault records, 0.007-0.028 in, loads 0-3 hp) and the
  fan-end 6203-2RS (25 fault records), each with the second half of the normal record 97.mat
  (its own channel) resampled from 48 kHz; 1 s windows.
dataset: cwru
root: ../../shared/data/cwru       # = ../shared/data/cwru from the repository root; --data overrides
records: null                      # null: each target's 12 kHz fault records + the normal record
window_s: 1.0
resample_hz: 12000
seed: 0
seeds: [0, 1, 2, 3, 4]             # corpus seed and training seed of every trained result (mean ± std)
normal_part: [0.5, 1.0]            # 97.mat: the second half is tested; its first half calibrated the corpora
classifiers:                       # name: parameters (classify.models defaults otherwise)
  rules: {}
  tree: {}
  logistic: {}
  forest: {n_estimators: 200}
  svm: {}
  hybrid: {n_estimators: 200}      # the forest + the rules' confirmed combs as a prior (docs/benchmark.md)
  mlp: {}                          # a small neural network on the same physics features (settings fixed beforehand)
  cnn_raw: {max_epochs: 12, patience: 3, augment: true}
  # cnn_envelope (issue 12, chosen on the drive end, docs/benchmark.md "The CNNs"): the envelope
  # spectrum over its local floor (running median of 1 order), one mean/std for all bins, and 3
  # shaft-modulated copies of each training window (modulation at orders 1-4, any machine's unbalance)
  cnn_envelope: {max_epochs: 12, patience: 3, augment: true, floor_orders: 1.0, standardise: global,
                 modulation_copies: 3}
# Two targets, neither tuned on the other: the drive end (6205-2RS, 60 fault records) and the fan
# end (6203-2RS, the paper's bearing, 25 fault records), each with its own transfer path
# calibrated on the first half of the healthy 97.mat (`frbd calibrate 97.mat --channel DE|FE
# --target-fs 12000 --part 0 0.5 --randomise`) and the same domain-randomised corpus
# (configs/cwru_dr.yaml: every range and its reason is written there). The first target is
# primary: the real-to-real splits, the noise, the uncalibrated comparison and the ablation run on it.
# The CNNs train on the same corpus with a recorded background: the same simulations (its twin:
# the same cases and seeds, integrated once) with a segment of the calibration's healthy record
# (its calibrated first half, the target's channel) in place of the synthetic noise; the feature
# models keep the synthetic noise. Chosen on the drive
# end (cnn_envelope 65.2 -> 83.0 %, feature models -5 points with it), kept after the fan-end check
# (cnn_envelope 56.9 -> 75.4 %; docs/benchmark.md "A recorded background")
targets:
  cwru_de:
    fault_end: DE
    channel: auto                  # DE of every record
    sim_to_real:
      background_classifiers: &recorded [cnn_raw, cnn_envelope]
      config: cwru_dr.yaml
      calibration: cwru_dr_calibration_de.yaml
      set: {}
      uncalibrated: [tree, logistic, forest, svm, mlp]   # also trained on cwru_dr without the calibration,
      uncalibrated_set: {sweep.0.samples: 50, sweep.1.samples: 50, sweep.2.samples: 50, sweep.3.samples: 50}
  cwru_fe:
    fault_end: FE
    channel: FE                    # the fan-end accelerometer of every record, 97.mat's too
    sim_to_real:
      config: cwru_dr.yaml
      calibration: cwru_dr_calibration_fe.yaml
      set: {bearing: 6203-2RS}
      uncalibrated: []
      background_classifiers: *recorded
da:                                # sim_to_real_da: the models adapted to the target's unlabelled windows
  classifiers: [tree, logistic, forest, svm, hybrid, mlp, cnn_raw, cnn_envelope]
  coral_classifiers: [cnn_envelope]   # sim_to_real_da_coral: deep CORAL on the unlabelled windows + AdaBN
  coral_weight: 1.0
  # dann_classifiers (sim_to_real_da_dann: DANN on the unlabelled windows + AdaBN): not set since
  # 2026-12-17, for the 30-minute budget. Of the two DA methods trained on the target windows the
  # one that does worse on the drive end leaves: DANN 66.9 ± 5.8 / 74.6 ± 5.2 % against CORAL's
  # 81.0 ± 1.5 / 76.2 ± 1.7 (full run of 322b7a2; docs/benchmark.md "The budget"). [cnn_envelope]
  # turns it on (about 65 s more)
  dann_classifiers: []
  # dann_weight: chosen on the drive end only (cnn_envelope, seeds 0-4, the highest mean of 0.1, 0.3
  # and 1.0: 62.3 ± 5.4, 62.6 ± 6.1, 57.4 ± 13.0 %; none beats the unadapted 65.9 ± 4.2), checked
  # once on the fan end (docs/benchmark.md "DANN")
  dann_weight: 0.3
  # dann_params (the DANN fits' own settings): not set. The ensemble of five with mixup passed its
  # decision rule (drive end 68.9 ± 0.0 against 62.6 ± 6.1 %), but with it the full run took 1810 s,
  # above the 30-minute budget, for no gain over AdaBN on the same ensemble (docs/benchmark.md
  # "DANN with the ensemble"): {cnn_envelope: {mixup: 0.2, n_members: 5}} turns it on
  # self_training_classifiers (sim_to_real_da_self, self-training on the pseudo-labels after AdaBN):
  # not set. Measured on the drive end by its rule, 82.6 +- 0.9 against AdaBN's 81.6 +- 1.4 %, and
  # on the fan end 74.6 +- 5.8 against 75.4 +- 4.4 (docs/benchmark.md "Self-training on the target's
  # pseudo-labels"): [cnn_envelope] turns it on (about 3 s per seed and target)
ablation:                          # the primary target's corpus in each variant, 40 signals per class
  set: {sweep.0.samples: 40, sweep.1.samples: 40, sweep.2.samples: 40, sweep.3.samples: 40}
  variants: [rigid_dry, rigid_grease, flexible_dry, flexible_grease]
  classifiers: [tree, logistic, forest, svm, mlp]
splits:                            # real -> real, every seed; on the primary target unless `targets`
  # leave one size out; null: every size (drive end 0.1778, 0.3556, 0.5334, 0.7112; fan end the first
  # three). On the fan end too, as the check of what is chosen on the drive end (docs/benchmark.md
  # "The fault-size split on both targets"); its inner-race records (one size) are not tested.
  # cnn_envelope here: the ensemble of five with mixup 0.2 ("Training stabilisers"), chosen on the drive
  # end's fault-size split (80.0 ± 4.2 against 68.3 ± 10.1 %), adopted because the fan end's check did
  # not get worse (76.2 ± 0.0 against 71.4 ± 6.7 %); sim->real keeps the single network
  # cnn_raw not here since 2026-12-17 (the budget): 33.7 ± 6.4 / 37.1 ± 10.3 % in the full run of
  # 322b7a2, far below cnn_envelope, the neural target's network (about 60 s)
  fault_size: {sizes_mm: null, targets: [cwru_de, cwru_fe],
               classifiers: [rules, tree, logistic, forest, svm, hybrid, mlp, cnn_envelope],
               params: {cnn_envelope: {mixup: 0.2, n_members: 5}}}
  # the CNNs only on the fault-size split (the issue's neural target), to keep the 30-minute budget
  load: {train_loads_hp: [0, 1], test_loads_hp: [2, 3], classifiers: [rules, tree, logistic, forest, svm, hybrid, mlp]}
  recording: {folds: 4, classifiers: [rules, tree, logistic, forest, svm, hybrid, mlp]}   # grouped k-fold over bearing_id
noise:
  snr_db: [10, 5, 0, -5]
  seed: 0
cache: null                        # null: REPORT/sims
workers: null                      # processes for the simulations and for the seeds' training (null: all cores; results do not depend on it)
quick:                             # --quick: what changes (must finish in < 60 s)
  # IR, ball and OR@6 at 0.007, 0.014 and 0.021 in, loads 1 and 2 hp, and the normal record
  records: [97, 106, 107, 119, 120, 131, 132, 170, 171, 186, 187, 198, 199, 210, 211, 223, 224, 235, 236]
  target_records: {cwru_fe: [97, 279, 283, 291, 295, 299, 302, 309]}   # fan end: IR, ball, OR@6/3/12
  seeds: [0, 1]
  max_duration_s: 5                # seconds of each record (97.mat has 5 s; its second half: 2.5 s)
  set: {replicates: 1, sweep.0.samples: 6, sweep.1.samples: 6, sweep.2.samples: 6, sweep.3.samples: 6}
  classifiers:
    forest: {n_estimators: 30}
    hybrid: {n_estimators: 30}
    cnn_raw: {max_epochs: 1}
    cnn_envelope: {max_epochs: 1, n_members: 1}   # never the fault-size split's ensemble under --quick
  recording_folds: 3
  snr_db: [10, -5]
  ablation_variants: [rigid_dry, flexible_grease]
  split_classifiers: [rules, tree, logistic, forest, svm, mlp]   # the CNNs' real splits only in the full run
  split_targets: [cwru_de]         # the fan end's fault-size split only in the full run (time; a test runs it)
  dann_classifiers: []             # no sim_to_real_da_dann (time; a test runs it on the quick corpora)
  background_classifiers: []       # no recorded-background corpora (time; a test runs them on the quick records)
