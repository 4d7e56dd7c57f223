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
        "e2h subject-report --config-json {params.cfg} --subject {wildcards.subject}"
        " --fragments {input} --out {output} > {log} 2>&1"
