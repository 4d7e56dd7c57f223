# Shared by all rules files: the effective configuration, path helpers, input functions, targets.
# No science here: everything testable lives in the e2h package.

import os

from snakemake.utils import min_version, validate

from e2h.config import ConfigError, resolve_config, validate_config
from e2h import workflow_paths as wp

min_version("9.0")

# The embedded default beside the Snakefile (a --configfile on the command line replaces it).
configfile: os.path.join(workflow.basedir, "config.yaml")

# preset ⊕ config.yaml ⊕ --config; fail at DAG build with one line naming the bad key.
try:
    _effective = validate_config(resolve_config(config))
except ConfigError as err:
    raise WorkflowError(str(err)) from None
config.clear()
config.update(_effective)
validate(config, "../schemas/config.schema.yaml")

PATHS = wp.WorkflowPaths.from_config(config)
SUBJECTS = wp.subjects(config)
RECORDINGS = {s: wp.recordings(config, s) for s in SUBJECTS}


wildcard_constraints:
    subject="[A-Za-z0-9]+",
    recording="[A-Za-z0-9_-]+",
    vocab="6|24",
    decoder="[a-z0-9_]+",


def stage_config(*sections):
    """The config sections a job needs (plus seed, paths, tracking) as ``@<file>`` for
    `e2h ... --config-json`: a JSON file named by its content under results/configs/, written
    when the DAG is built. Shell commands stay short (a failed job's error is not buried under
    the config), and a changed config is a changed file name, so its jobs re-run."""
    keys = ("seed", "preset", "results_dir", "resources_dir", "tracking", *sections)
    path = wp.write_stage_config({k: config[k] for k in keys if k in config},
                                 PATHS.stage_config_dir)
    return f"@{path}"


# --- input functions and resources of the stage rules ------------------------------------


def synth_run_mb(bytes_per_sample):
    """MB of one synthetic run (channels × samples) at ``bytes_per_sample``."""
    eeg = config["synth"]["eeg"]
    per_run_trials = len(config["vocabulary"]["words"]) * eeg["n_repetitions"] / (
        eeg["n_sessions"] * eeg["runs_per_session"])
    seconds = 12 + per_run_trials * 4.5
    return bytes_per_sample * eeg["n_channels"] * eeg["sfreq"] * seconds / 2**20


def synth_mem_mb(wildcards):
    """Peak memory of one synthetic run: ~12 float32 copies of (channels × samples)."""
    return int(1000 + 12 * synth_run_mb(4))


def bids_subject_inputs(wildcards):
    """The subject's BIDS folder and the dataset description (made by rules when synthetic)."""
    return {
        "subject": PATHS.bids_subject_dir(wildcards.subject),
        "description": PATHS.bids_dataset_description,
    }


DECODER_FILES = ("predictions.tsv", "metrics.json", "model.pt", "confusion.tsv",
                 "confusion.png", "learning_curves.png")


def decoder_outputs():
    """Every file of every configured decoder of one {subject} × {vocab} job."""
    return [str(PATHS.decoder_dir("{subject}", "{vocab}", d) / name)
            for d in config["decoder"]["decoders"] for name in DECODER_FILES]


def decode_mem_mb(wildcards, input):
    """features.npz unpacked: the band covariances double (triangles → matrices), are stacked
    with the baseline's and whitened per fold; about 4× the file, plus torch and the model."""
    return int(1500 + 4 * input.size_mb)


def preprocess_mem_mb(wildcards):
    """About 6 float64 copies of a run (measured: a 1035 s, 128-channel, 1 kHz run peaks at
    6.4 GB in preprocess_run and 6.8 GB in clean_subject)."""
    return int(1500 + 6 * synth_run_mb(8))


def clean_subject_inputs(wildcards):
    labels = RECORDINGS[wildcards.subject]
    return {
        "runs": [PATHS.prep_run(wildcards.subject, r, "raw.fif") for r in labels],
        "events": [PATHS.prep_run(wildcards.subject, r, "events.tsv") for r in labels],
        "summaries": [PATHS.prep_run(wildcards.subject, r, "summary.json") for r in labels],
    }


def dataset_report_inputs(wildcards):
    inputs = bids_subject_inputs(wildcards)
    if PATHS.is_synthetic:
        inputs["truth"] = PATHS.synth_truth_dir(wildcards.subject)
    return inputs


def subject_decoder_dirs(subject):
    """Result folders of every vocabulary × configured decoder of one subject."""
    return [
        PATHS.decoder_dir(subject, v, d)
        for v in ("6", "24")
        for d in config["decoder"]["decoders"]
    ]


def accuracy_table_inputs(wildcards):
    predictions = [
        folder / "predictions.tsv" for s in SUBJECTS for folder in subject_decoder_dirs(s)
    ]
    inputs = {"predictions": predictions}
    if PATHS.is_synthetic:
        inputs["oracle"] = PATHS.synth_oracle_table
    return inputs


def decoding_report_inputs(wildcards):
    """metrics.json and predictions.tsv of the subject's decoders (+ the oracle when synthetic)."""
    folders = subject_decoder_dirs(wildcards.subject)
    inputs = {
        "metrics": [f / "metrics.json" for f in folders],
        "predictions": [f / "predictions.tsv" for f in folders],
    }
    if PATHS.is_synthetic:
        inputs["oracle"] = PATHS.synth_oracle_table
    return inputs


def report_fragments(wildcards):
    """Fragment folders of one subject, in report order; later stages add theirs here."""
    fragments = [PATHS.data_report_dir(wildcards.subject),
                 PATHS.preprocess_outputs(wildcards.subject)["report"]]
    if PATHS.is_synthetic:
        fragments.append(PATHS.preprocess_validation_report(wildcards.subject))
    fragments.append(PATHS.decoding_report(wildcards.subject))
    fragments.append(PATHS.generation_report)
    return fragments


def all_targets():
    # motion_targets() comes from motion.smk, included before `rule all` is evaluated.
    targets = [PATHS.subject_report(s) for s in SUBJECTS] + [PATHS.accuracy_table]
    if PATHS.is_synthetic:
        targets += [PATHS.synth_oracle_table, PATHS.preprocess_validation_table]
    return targets + motion_targets() + generation_targets() + control_targets()
