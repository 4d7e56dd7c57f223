# E2H workflow configuration: the embedded default.
#
# The effective configuration is   preset  ⊕  this file  ⊕  --config KEY=VALUE   (later wins,
# merged key by key). Presets live in workflow/presets/{tiny,default,paper}.yaml and set data
# sizes and training budgets; every key, its meaning, type, range and default is documented in
# workflow/schemas/config.schema.yaml. Examples:
#   snakemake --cores 2                                   # default preset, synthetic data
#   snakemake --cores 2 --config preset=tiny              # the test-sized run
#   snakemake --cores 2 --config preset=paper synth='{eeg: {n_subjects: 2}}'
#   snakemake --cores 2 --config eeg='{bids_root: /data/my_bids, task: rest}'

preset: default
seed: 20261213

vocabulary:
  # The 24 motion keywords; the first-class 6-word subset must be a subset of them.
  words: [running, jumping, dancing, battle, cowboy, walking,
          waving, kicking, squatting, turning, sitting, clapping,
          punching, throwing, crawling, climbing, swimming, bowing,
          stretching, skipping, hopping, marching, spinning, lunging]
  subset6: [running, jumping, dancing, battle, cowboy, walking]

eeg:
  # null: use the synthetic dataset that the workflow generates under resources/synth_eeg.
  # Set to your BIDS root (and task, keyword_map, montage) to run on real data.
  bids_root: null

tracking:
  # null: sqlite:///results/mlflow.db (MLFLOW_TRACKING_URI, when set, wins over both).
  uri: null
  experiment: e2h
  # true: jobs' runs are written to MLflow when the invocation ends (saves ~3.5 CPU s per job);
  # false: each job writes its own run as it finishes.
  deferred: true

# motion:                       # human motion source (default: the built-in synthetic library)
#   source: bvh                 # synthetic | amass | bvh
#   bvh_root: ../shared/data/cmu_bvh      # + bvh_index (default <bvh_root>/INDEX.tsv)
#   # source: amass
#   # amass_root: /data/AMASS
#   # amass_keywords: {walking: "CMU/*/*walk*_poses.npz", jumping: ["CMU/*/*jump*_poses.npz"]}
#   # smpl_model_dir: /data/smpl          # shape-accurate joints via smplx (never downloaded)
# robot: {}                     # null keys → Tien Kung Lite; another robot: mjcf, joints, keypoints, sole_sites
