# The EEG dataset: synthetic BIDS generation (when eeg.bids_root is null) and the dataset report.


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
        "e2h synth-eeg --config-json {params.cfg} --subject {wildcards.subject}"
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
        "e2h synth-eeg-dataset --config-json {params.cfg} --subjects {params.subjects}"
        " --bids-root {params.bids_root} --truth-root {params.truth_root}"
        " > {log} 2>&1"


rule dataset_report:
    input:
        unpack(dataset_report_inputs),
    output:
        directory(PATHS.data_report_dir("{subject}")),
    params:
        cfg=stage_config("vocabulary", "eeg", "report"),
        bids_root=PATHS.bids_root,
        truth=lambda w: f"--truth-dir {PATHS.synth_truth_dir(w.subject)}"
        if PATHS.is_synthetic
        else "",
    log:
        "logs/dataset_report/sub-{subject}.log",
    benchmark:
        "benchmarks/dataset_report/sub-{subject}.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=eeg_runtime(10, 200, bytes_per_sample=4),
    conda:
        "../../envs/eeg.yaml"
    shell:
        "e2h data-report --config-json {params.cfg} --subject {wildcards.subject}"
        " --bids-root {params.bids_root} {params.truth} --out {output} > {log} 2>&1"
