# The paper's scale: 10 subjects, 128 channels at 1000 Hz, 24 words x 250 repetitions, 4 sessions.
synth:
  eeg:
    n_subjects: 10
    n_sessions: 4
    runs_per_session: 6
    n_repetitions: 250
    n_channels: 128
    sfreq: 1000.0
    oracle_folds: 5
    save_clean: false
    signal:
      snr_db_range: [-31.0, -24.0]   # paper-like: the oracle near the paper's accuracies
# Motion: 8 clips per keyword (192), 6 s each, 8 IK iterations per frame.
motion:
  model: train   # MotionGPT-sized models, trained in the DAG
  synth:
    variations_per_keyword: 8
    duration_s: 6.0
  retarget:
    ik_iterations: 8
  # Generation at MotionGPT's sizes: codebook 512 x 512 (T2M-GPT's VQ-VAE, width 512), a
  # GPT-2-small-sized decoder (12 layers, d=768), T2M-evaluator-sized judge embeddings (512);
  # 40 training clips per keyword, 10 generated per keyword (multimodality needs several).
  features: {train_variations_per_keyword: 40}
  tokenizer: {width: 512, code_dim: 512, n_codes: 512, depth: 3, steps: 100000, batch_size: 256, lr: 2.0e-4}
  lm: {d_model: 768, n_heads: 12, n_layers: 12, ffn_dim: 3072, max_len: 128, steps: 100000, batch_size: 64, lr: 1.0e-4}
  judge: {width: 512, embed_dim: 512, n_layers: 4, steps: 20000, batch_size: 128, lr: 1.0e-4}
  generate: {clips_per_keyword: 10}
preprocess:
  ica:
    n_components: 40
    max_fit_s: 2400
# Decoders: the paper's Conformer (2 blocks, d=512, 8 heads, FFN 1024) and optimisation
# (AdamW 1e-4, weight decay 0.05, 500 warm-up steps, linear decay to 1e-6, batch 256, 100 epochs).
features:
  n_bands: 16
decoder:
  decoders: [conformer, conformer_nossl, conformer_power, eegnet, csp, fbcsp, wavelet_lda, chance]
  conformer: {d_model: 512, n_heads: 8, ffn_dim: 1024, n_blocks: 2, alpha: 0.5, beta: 0.5}
  train: {lr: 1.0e-4, weight_decay: 0.05, warmup_steps: 500, final_lr: 1.0e-6, batch_size: 256,
          epochs: 100}
# Control: the paper preset trains its own policy (the default uses the committed release,
# trained with the `full` preset: workflow/presets/full.yaml), 3M steps of PPO+AMP
# (resumable with `e2h control train --resume`), randomisation on, 10 eval episodes.
control:
  policy: train
  optimiser: {clips: all}
  randomization: {enabled: true}
  ppo: {total_timesteps: 3000000, n_envs: 4, n_steps: 1024, batch_size: 1024, n_epochs: 5,
        learning_rate: 2.0e-4, gamma: 0.97}
  eval: {episodes: 10, randomize: true}
  render: {max_seconds: 6.0}
closedloop:
  decoders: [conformer, fbcsp, chance]
  episodes_per_intent: 20
  rollouts_per_clip: 4
