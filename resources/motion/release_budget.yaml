# The budget the motion release in this folder was trained with: the default preset's sizes at
# twice its steps (tokenizer 1200, LM 1200, judge 800; about 20 min on the shared 2-core machine).
# The full preset uses the same sizes: its former larger ones (4000 / 3000 / 1600 steps, 128 /
# d=192 wide) collapsed the tokenizer when they were run (docs/motion.md).
#   snakemake --cores 2 --configfile config.yaml resources/motion/mocap_sources.yaml \
#       resources/motion/release_budget.yaml -- results/motion/generation_eval.tsv \
#       results/motion/judge_eval.tsv
motion:
  tokenizer: {width: 64, code_dim: 64, n_codes: 128, depth: 2, steps: 1200}
  lm: {d_model: 128, n_heads: 4, n_layers: 3, ffn_dim: 256, steps: 1200}
  judge: {width: 64, embed_dim: 32, n_layers: 3, steps: 800, augment_copies: 3}
