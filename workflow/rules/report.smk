# The per-subject HTML report (mne.Report), assembled from every stage's report fragment.


rule subject_report:
    input:
        report_fragments,
    output:
        report(PATHS.subject_report("{subject}"), category="Subject reports",
               labels={"subject": "{subject}"}),
    params:
        cfg=stage_config(),
    log:
        "logs/subject_report/sub-{subject}.log",
    benchmark:
        "benchmarks/subject_report/sub-{subject}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=15,
    conda:
        "../../envs/report.yaml"
    shell:
        "e2h report subject --config-json {params.cfg} --subject {wildcards.subject}"
        " --fragments {input} --out {output} > {log} 2>&1"


rule summary_report:
    input:
        accuracy=PATHS.accuracy_table,
        closed_loop=PATHS.closed_loop_summary,
        curve=PATHS.closed_loop_curve,
        generation=PATHS.generation_eval,
        control=[CONTROL_DIR / p / "eval.tsv" for p in POLICIES],
    output:
        report(PATHS.summary_report, category="Subject reports", labels={"subject": "all"}),
    params:
        cfg=stage_config("closedloop"),
        subjects=SUBJECTS,
    log:
        "logs/summary_report.log",
    benchmark:
        "benchmarks/summary_report.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=15,
    conda:
        "../../envs/report.yaml"
    shell:
        "e2h report summary --config-json {params.cfg} --accuracy-table {input.accuracy}"
        " --closed-loop-summary {input.closed_loop} --closed-loop-curve {input.curve}"
        " --generation-eval {input.generation} --control-evals {input.control}"
        " --subjects {params.subjects} --out {output} > {log} 2>&1"
