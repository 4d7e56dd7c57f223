# The synthetic data (the embedded default): EEG written as BIDS (when eeg.bids_root is null) and
# the keyword motion library written as AMASS-format npz (when motion.source is synthetic).


rule synthesize_eeg:
    output:
        bids=directory(PATHS.synth_bids_root / "sub-{subject}"),
        truth=directory(PATHS.synth_truth_root / "sub-{subject}"),
    params:
        cfg=stage_config("vocabulary", "synth"),
        bids_root=PATHS.synth_bids_root,
        truth_root=PATHS.synth_truth_root,
    log:
        "logs/synthesize_eeg/sub-{subject}.log",
    benchmark:
        "benchmarks/synthesize_eeg/sub-{subject}.tsv"
    threads: 1
    resources:
        mem_mb=synth_mem_mb,
        runtime=eeg_runtime(5, 100, bytes_per_sample=4),
    conda:
        "../../envs/eeg.yaml"
    shell:
        "e2h synth eeg --config-json {params.cfg} --subject {wildcards.subject}"
        " --bids-root {params.bids_root} --truth-root {params.truth_root}"
        " > {log} 2>&1"


rule synthesize_eeg_dataset:
    input:
        subjects=expand(PATHS.synth_bids_root / "sub-{subject}", subject=SUBJECTS),
        truth=expand(PATHS.synth_truth_root / "sub-{subject}", subject=SUBJECTS),
    output:
        description=PATHS.synth_bids_root / "dataset_description.json",
        participants=PATHS.synth_bids_root / "participants.tsv",
        oracle=PATHS.synth_oracle_table,
    params:
        cfg=stage_config("vocabulary", "synth"),
        subjects=" ".join(SUBJECTS),
        bids_root=PATHS.synth_bids_root,
        truth_root=PATHS.synth_truth_root,
    log:
        "logs/synthesize_eeg_dataset.log",
    benchmark:
        "benchmarks/synthesize_eeg_dataset.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=_minutes(10, len(SUBJECTS) / 200, subject_mb(4)),
    conda:
        "../../envs/eeg.yaml"
    shell:
        "e2h synth eeg-dataset --config-json {params.cfg} --subjects {params.subjects}"
        " --bids-root {params.bids_root} --truth-root {params.truth_root}"
        " > {log} 2>&1"


rule synthesize_motion:
    output:
        [MOTION_CLIPS[c].path for c in sorted(MOTION_CLIPS) if MOTION_CLIPS[c].synthetic],
    params:
        cfg=stage_config("vocabulary", "motion"),
        out_dir=PATHS.synth_motion_dir,
    log:
        "logs/synthesize_motion.log",
    benchmark:
        "benchmarks/synthesize_motion.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=_minutes(5, 0.05, len(MOTION_CLIPS)),
    conda:
        "../../envs/motion.yaml"
    shell:
        "e2h synth motion --config-json {params.cfg} --out-dir {params.out_dir} > {log} 2>&1"
