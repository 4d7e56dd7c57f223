# Cluster runs through the SLURM executor plugin (snakemake-executor-plugin-slurm, pinned in
# pyproject.toml):
#   snakemake --workflow-profile workflow/profiles/slurm --config preset=paper
# Every rule declares threads and resources mem_mb and runtime (minutes; estimated from the
# config's sizes in workflow/rules/common.smk), which become each job's sbatch request; set your
# partition and account below. With many jobs writing to MLflow at once, run `mlflow server`
# and export MLFLOW_TRACKING_URI (README, "Scaling out"); jobs inherit the submitting shell's
# environment (sbatch --export=ALL), and with it the invocation's parent run (E2H_INVOCATION).
executor: slurm
jobs: 100
latency-wait: 60
rerun-incomplete: true
printshellcmds: true
default-resources:
  slurm_partition: "compute"
  slurm_account: ""
  runtime: 60
  mem_mb: 4000
set-resources:
  # The decoders train on CUDA when the node has it (decoder.device: auto); the other rules
  # run on CPU.
  decode:
    gpu: 1
