# EEG: the dataset report of the raw recordings, preprocessing per run (bad channels, line noise,
# reference) and per subject (ICA + ICLabel, band-pass, one cleaned raw), and — on synthetic
# data — validation against the ground truth.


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
        "e2h eeg dataset-report --config-json {params.cfg} --subject {wildcards.subject}"
        " --bids-root {params.bids_root} {params.truth} --out {output} > {log} 2>&1"


rule preprocess_run:
    input:
        unpack(bids_subject_inputs),
    output:
        fif=PATHS.prep_run("{subject}", "{recording}", "raw.fif"),
        events=PATHS.prep_run("{subject}", "{recording}", "events.tsv"),
        summary=PATHS.prep_run("{subject}", "{recording}", "summary.json"),
    params:
        cfg=stage_config("vocabulary", "eeg", "preprocess"),
        bids_root=PATHS.bids_root,
    log:
        "logs/preprocess_run/sub-{subject}_{recording}.log",
    benchmark:
        "benchmarks/preprocess_run/sub-{subject}_{recording}.tsv"
    threads: 1
    resources:
        mem_mb=preprocess_mem_mb,
        runtime=eeg_runtime(5, 50, per_run=True),
    conda:
        "../../envs/eeg.yaml"
    shell:
        "e2h eeg preprocess-run --config-json {params.cfg} --bids-root {params.bids_root}"
        " --subject {wildcards.subject} --recording {wildcards.recording}"
        " --out-fif {output.fif} --out-events {output.events} --out-summary {output.summary}"
        " > {log} 2>&1"


rule clean_subject:
    input:
        unpack(clean_subject_inputs),
    output:
        clean=PATHS.preprocess_outputs("{subject}")["clean"],
        events=PATHS.preprocess_outputs("{subject}")["events"],
        ica=PATHS.preprocess_outputs("{subject}")["ica"],
        labels=PATHS.preprocess_outputs("{subject}")["labels"],
        summary=PATHS.preprocess_outputs("{subject}")["summary"],
        report=directory(PATHS.preprocess_outputs("{subject}")["report"]),
    params:
        cfg=stage_config("vocabulary", "eeg", "preprocess", "report"),
        out_dir=lambda w: PATHS.eeg_dir(w.subject),
    log:
        "logs/clean_subject/sub-{subject}.log",
    benchmark:
        "benchmarks/clean_subject/sub-{subject}.tsv"
    threads: 1
    resources:
        mem_mb=preprocess_mem_mb,
        runtime=eeg_runtime(10, 100),
    conda:
        "../../envs/eeg.yaml"
    shell:
        "e2h eeg clean-subject --config-json {params.cfg} --subject {wildcards.subject}"
        " --runs {input.runs} --out-dir {params.out_dir} > {log} 2>&1"


rule validate_preprocessing:
    input:
        clean=PATHS.preprocess_outputs("{subject}")["clean"],
        ica=PATHS.preprocess_outputs("{subject}")["ica"],
        labels=PATHS.preprocess_outputs("{subject}")["labels"],
        truth=PATHS.synth_truth_dir("{subject}"),
        subject=PATHS.bids_subject_dir("{subject}"),
    output:
        validation=PATHS.preprocess_validation("{subject}"),
        report=directory(PATHS.preprocess_validation_report("{subject}")),
    params:
        cfg=stage_config("vocabulary", "eeg", "preprocess", "synth"),
        bids_root=PATHS.bids_root,
        eeg_dir=lambda w: PATHS.eeg_dir(w.subject),
    log:
        "logs/validate_preprocessing/sub-{subject}.log",
    benchmark:
        "benchmarks/validate_preprocessing/sub-{subject}.tsv"
    threads: 1
    resources:
        mem_mb=preprocess_mem_mb,
        runtime=eeg_runtime(10, 200),
    conda:
        "../../envs/eeg.yaml"
    shell:
        "e2h eeg validate --config-json {params.cfg} --subject {wildcards.subject}"
        " --bids-root {params.bids_root} --truth-dir {input.truth} --eeg-dir {params.eeg_dir}"
        " --out {output.validation} --fragment {output.report} > {log} 2>&1"


rule preprocessing_table:
    input:
        expand(PATHS.preprocess_validation("{subject}"), subject=SUBJECTS),
    output:
        report(PATHS.preprocess_validation_table, category="EEG preprocessing",
               subcategory="Validation against the ground truth"),
    params:
        cfg=stage_config(),
    log:
        "logs/preprocessing_table.log",
    benchmark:
        "benchmarks/preprocessing_table.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=10,
    conda:
        "../../envs/eeg.yaml"
    shell:
        "e2h eeg validation-table --config-json {params.cfg} --inputs {input} --out {output}"
        " > {log} 2>&1"
