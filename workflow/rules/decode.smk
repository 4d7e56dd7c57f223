# Keyword decoding: cue-locked wavelet features per subject, cross-validated decoders per
# subject × vocabulary (6 / 24 words), every configured decoder in one job (one import, one
# load of the features), the paper-layout accuracy table, and the
# decoding section of each subject's report.


rule decode_features:
    input:
        clean=PATHS.preprocess_outputs("{subject}")["clean"],
        events=PATHS.preprocess_outputs("{subject}")["events"],
    output:
        PATHS.features("{subject}"),
    params:
        cfg=stage_config("vocabulary", "features"),
    log:
        "logs/decode_features/sub-{subject}.log",
    benchmark:
        "benchmarks/decode_features/sub-{subject}.tsv"
    threads: 1
    resources:
        mem_mb=preprocess_mem_mb,
        runtime=eeg_runtime(10, 200),
    conda:
        "../../envs/eeg.yaml"
    shell:
        "e2h decode features --config-json {params.cfg} --raw {input.clean} --events {input.events}"
        " --out {output} > {log} 2>&1"


rule decode:
    input:
        PATHS.features("{subject}"),
    output:
        decoder_outputs(),
    params:
        cfg=stage_config("vocabulary", "features", "decoder"),
        decoders=config["decoder"]["decoders"],
        out_root=lambda w: PATHS.vocab_dir(w.subject, w.vocab),
    log:
        "logs/decode/sub-{subject}_vocab-{vocab}.log",
    benchmark:
        "benchmarks/decode/sub-{subject}_vocab-{vocab}.tsv"
    threads: 1
    resources:
        mem_mb=decode_mem_mb,
        runtime=decode_runtime,
    conda:
        "../../envs/eeg.yaml"
    shell:
        "e2h decode train --config-json {params.cfg} --features {input} --decoders {params.decoders}"
        " --vocab {wildcards.vocab} --subject {wildcards.subject} --threads {threads}"
        " --out-root {params.out_root} > {log} 2>&1"


rule accuracy_table:
    input:
        unpack(accuracy_table_inputs),
    output:
        table=report(PATHS.accuracy_table, category="EEG decoding", subcategory="Accuracy table"),
        rendered=PATHS.accuracy_table.with_suffix(".md"),
        pooled=directory(PATHS.pooled_confusion_dir),
    params:
        cfg=stage_config(),
        oracle=lambda w, input: f"--oracle {input.oracle}" if "oracle" in input.keys() else "",
    log:
        "logs/accuracy_table.log",
    benchmark:
        "benchmarks/accuracy_table.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=10,
    conda:
        "../../envs/eeg.yaml"
    shell:
        "e2h decode accuracy-table --config-json {params.cfg} --predictions {input.predictions}"
        " {params.oracle} --out {output.table} --rendered {output.rendered}"
        " --pooled-dir {output.pooled} > {log} 2>&1"


rule decoding_report:
    input:
        unpack(decoding_report_inputs),
    output:
        directory(PATHS.decoding_report("{subject}")),
    params:
        cfg=stage_config(),
        dirs=lambda w: subject_decoder_dirs(w.subject),
        oracle=lambda w, input: f"--oracle {input.oracle}" if "oracle" in input.keys() else "",
    log:
        "logs/decoding_report/sub-{subject}.log",
    benchmark:
        "benchmarks/decoding_report/sub-{subject}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=15,
    conda:
        "../../envs/eeg.yaml"
    shell:
        "e2h decode report --config-json {params.cfg} --subject {wildcards.subject}"
        " --decoder-dirs {params.dirs} {params.oracle} --out {output} > {log} 2>&1"
