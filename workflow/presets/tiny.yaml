# Test-sized: the whole DAG in a few minutes on 2 cores.
synth:
  eeg:
    n_subjects: 2
    n_sessions: 1
    runs_per_session: 1
    n_repetitions: 6
    n_channels: 32
    sfreq: 250.0
    oracle_folds: 3
# Motion: the 6-word subset, one 2 s clip each, 3 IK iterations per frame (about a minute on
# 2 cores; each retarget job is dominated by start-up and MLflow logging, not by the IK).
motion:
  model: train   # the tests train the three models (seconds)
  batch_size: 4   # two batches, so the tests see more than one
  synth:
    keywords: [running, jumping, dancing, battle, cowboy, walking]
    variations_per_keyword: 1
    duration_s: 2.0
  retarget:
    ik_iterations: 3
  # Generation (tokenizer + LM + judge): seconds each; 4 training clips per keyword, 1 generated.
  features: {train_variations_per_keyword: 4}
  tokenizer: {width: 32, code_dim: 32, n_codes: 64, depth: 1, steps: 150, window: 48}
  lm: {d_model: 64, n_heads: 4, n_layers: 2, ffn_dim: 128, max_len: 48, steps: 150}
  judge: {width: 32, embed_dim: 16, n_layers: 2, steps: 150}
  generate: {clips_per_keyword: 1, max_tokens: 30}
preprocess:
  ica:
    n_components: 15
    max_fit_s: 600
# Decoders: seconds per subject (8 bands, a 1-block d=32 Conformer, 20 epochs at most).
features:
  n_bands: 8
decoder:
  n_folds: 3
  conformer: {d_model: 32, n_heads: 4, ffn_dim: 64, n_blocks: 1, conv_kernel: 3}
  fbcsp: {bands: [[4.0, 8.0], [8.0, 13.0], [13.0, 30.0]], n_components: 4}
  train: {lr: 1.0e-3, warmup_steps: 10, final_lr: 1.0e-5, batch_size: 32, epochs: 20, patience: 5}
# Control: seconds per rule (tests the path, trains nothing useful): 2 short PPO+AMP rollouts,
# 2 feasibility passes, a 4-sample optimiser on the training clips, 1 eval episode per clip
# without randomisation, 1 s renders.
control:
  ppo: {total_timesteps: 512, n_envs: 2, n_steps: 128, batch_size: 128, n_epochs: 1, net_arch: [64, 64]}
  optimiser: {clips: train, horizon_s: 0.2, n_knots: 2, samples: 4}
  distill: {bc_epochs: 2, dagger_rounds: 1, dagger_episodes: 1, dagger_epochs: 1, dagger_max_s: 0.2, finetune_timesteps: 256}
  amp: {hidden: [64, 64], batch_size: 128, epochs: 1}
  feasibility: {passes: 2}
  eval: {episodes: 1, randomize: false}
  render: {width: 160, height: 120, fps: 10, max_seconds: 1.0}
# Closed loop: 2 episodes per intent, 1 measured execution per generated clip.
closedloop:
  episodes_per_intent: 2
  rollouts_per_clip: 1
  fresh: {trials_per_keyword: 2}
  adaptation: {cap_db: 1.0}   # levels 0 and 1 dB
  report: {attempts: 2, frames: 3}
