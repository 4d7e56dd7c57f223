# Human motion in, robot motion out (synthetic keyword library / AMASS / BVH → retargeted robot
# clips), keyword → generated motion (tokenizer + LM), the motion judge. motion_targets() and
# generation_targets() list what `all` needs; MOTION_CLIPS and MOTION_BATCHES come from common.smk.

from functools import partial


wildcard_constraints:
    clip="[A-Za-z0-9_.-]+",


# Called by all_targets() in common.smk (a partial, not a def: snakemake --lint wants no
# functions beside rules).
motion_targets = partial(PATHS.motion_targets, sorted(MOTION_CLIPS))


# One import_motion_<batch> and one retarget_<batch> rule per batch of clips (outputs must be
# known without wildcards, so the batches are rules of their own). The batch label travels as
# a param: a shell f-string would be evaluated again when the job runs, after the loop ended.
for _batch, _clips in MOTION_BATCHES.items():

    rule:
        name:
            f"import_motion_{_batch}"
        input:
            [MOTION_CLIPS[c].path for c in _clips],
        output:
            [PATHS.motion_library_clip(c) for c in _clips],
        params:
            cfg=stage_config("vocabulary", "motion"),
            batch=_batch,
        log:
            f"logs/import_motion/{_batch}.log",
        benchmark:
            f"benchmarks/import_motion/{_batch}.tsv"
        threads: 1
        resources:
            mem_mb=500,
            runtime=_minutes(5, 0.05, len(_clips)),
        conda:
            "../../envs/motion.yaml"
        shell:
            "e2h motion import --config-json {params.cfg} --batch {params.batch} > {log} 2>&1"

    rule:
        name:
            f"retarget_{_batch}"
        input:
            [PATHS.motion_library_clip(c) for c in _clips],
        output:
            clips=[PATHS.robot_clip(c) for c in _clips],
            metrics=[PATHS.retarget_metrics(c) for c in _clips],
            figures=[PATHS.retarget_figure(c) for c in _clips],
        params:
            cfg=stage_config("vocabulary", "motion", "robot"),
            batch=_batch,
        log:
            f"logs/retarget/{_batch}.log",
        benchmark:
            f"benchmarks/retarget/{_batch}.tsv"
        threads: 1
        resources:
            mem_mb=800,
            runtime=retarget_runtime(len(_clips)),
        conda:
            "../../envs/motion.yaml"
        shell:
            "e2h motion retarget --config-json {params.cfg} --batch {params.batch} > {log} 2>&1"


rule library_summary:
    input:
        [PATHS.motion_library_clip(c) for c in sorted(MOTION_CLIPS)],
    output:
        summary=report(PATHS.library_summary, category="Motion", subcategory="Library"),
        clips=PATHS.library_clips_table,
    params:
        cfg=stage_config("vocabulary", "motion"),
    log:
        "logs/library_summary.log",
    benchmark:
        "benchmarks/library_summary.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=10,
    conda:
        "../../envs/motion.yaml"
    shell:
        "e2h motion library-summary --config-json {params.cfg} --library {input}"
        " --out {output.summary} --clips-out {output.clips} > {log} 2>&1"


rule retarget_summary:
    input:
        [PATHS.retarget_metrics(c) for c in sorted(MOTION_CLIPS)],
    output:
        report(PATHS.retarget_summary, category="Motion", subcategory="Retargeting"),
    params:
        cfg=stage_config("vocabulary", "motion", "robot"),
    log:
        "logs/retarget_summary.log",
    benchmark:
        "benchmarks/retarget_summary.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=10,
    conda:
        "../../envs/motion.yaml"
    shell:
        "e2h motion retarget-summary --config-json {params.cfg} --metrics {input} --out {output}"
        " > {log} 2>&1"


# --- keyword → human motion (tokenizer + LM) → robot; the motion judge ----------------------
# Generated clip names {keyword}_{k} are known from the config (motion.generate).

from e2h.motion.release import MODEL_FILES as MOTION_MODEL_FILES, MODELS as MOTION_MODELS
from e2h.motion.release import check_release, release_dir
from e2h.motion.settings import MotionSettings
from e2h.motion.sources import generated_names, generation_keywords
from e2h.settings import from_config

GENERATED_CLIPS = generated_names(config)
MOTION = from_config(MotionSettings, config)
if MOTION.model == "release":
    try:
        check_release(MOTION, generation_keywords(config))
    except ConfigError as err:  # one line naming the key, no traceback
        raise WorkflowError(str(err)) from None

# Called by all_targets() in common.smk (a partial, like motion_targets).
generation_targets = partial(PATHS.generation_targets, GENERATED_CLIPS)


rule motion_training_set:
    input:
        [PATHS.motion_library_clip(c) for c in sorted(MOTION_CLIPS)],
    output:
        PATHS.motion_training_set,
    params:
        cfg=stage_config("vocabulary", "motion"),
    log:
        "logs/motion_training_set.log",
    benchmark:
        "benchmarks/motion_training_set.tsv"
    threads: 1
    resources:
        mem_mb=800,
        runtime=_minutes(10, 0.05, len(MOTION_CLIPS)),
    conda:
        "../../envs/motion.yaml"
    shell:
        "e2h motion training-set --config-json {params.cfg} --library {input}"
        " --out {output} > {log} 2>&1"


# motion.model: train trains the three models here; release installs the committed release
# (resources/motion/, checked at DAG build) into the same files, so everything downstream (the
# generation, the evaluations, control and the closed loop) reads one model folder.
if MOTION.model == "train":

    rule train_motion_tokenizer:
        input:
            PATHS.motion_training_set,
        output:
            model=PATHS.motion_model("tokenizer"),
            summary=PATHS.motion_model_summary("tokenizer"),
        params:
            cfg=stage_config("vocabulary", "motion"),
        log:
            "logs/train_motion_tokenizer.log",
        benchmark:
            "benchmarks/train_motion_tokenizer.tsv"
        threads: 1
        resources:
            mem_mb=1500,
            runtime=motion_train_runtime("tokenizer"),
        conda:
            "../../envs/motion.yaml"
        shell:
            "e2h motion train-tokenizer --config-json {params.cfg} --training-set {input}"
            " --out {output.model} --summary {output.summary} --threads {threads} > {log} 2>&1"


    rule train_motion_lm:
        input:
            training=PATHS.motion_training_set,
            tokenizer=PATHS.motion_model("tokenizer"),
        output:
            model=PATHS.motion_model("lm"),
            summary=PATHS.motion_model_summary("lm"),
        params:
            cfg=stage_config("vocabulary", "motion"),
        log:
            "logs/train_motion_lm.log",
        benchmark:
            "benchmarks/train_motion_lm.tsv"
        threads: 1
        resources:
            mem_mb=1500,
            runtime=motion_train_runtime("lm"),
        conda:
            "../../envs/motion.yaml"
        shell:
            "e2h motion train-lm --config-json {params.cfg} --training-set {input.training}"
            " --tokenizer {input.tokenizer} --out {output.model} --summary {output.summary}"
            " --threads {threads} > {log} 2>&1"


    rule train_motion_judge:
        input:
            PATHS.motion_training_set,
        output:
            model=PATHS.motion_model("judge"),
            summary=PATHS.motion_model_summary("judge"),
        params:
            cfg=stage_config("vocabulary", "motion", "robot"),
        log:
            "logs/train_motion_judge.log",
        benchmark:
            "benchmarks/train_motion_judge.tsv"
        threads: 1
        resources:
            mem_mb=1500,
            runtime=motion_train_runtime("judge"),
        conda:
            "../../envs/motion.yaml"
        shell:
            "e2h motion train-judge --config-json {params.cfg} --training-set {input}"
            " --out {output.model} --summary {output.summary} --threads {threads} > {log} 2>&1"


else:
    MOTION_RELEASE = release_dir(MOTION)

    rule install_motion_release:
        input:
            [MOTION_RELEASE / f for f in (*MOTION_MODEL_FILES, "manifest.json")],
        output:
            [PATHS.motion_model(m) for m in MOTION_MODELS]
            + [PATHS.motion_model_summary(m) for m in MOTION_MODELS],
        params:
            cfg=stage_config("vocabulary", "motion", "robot"),
            release=MOTION_RELEASE,
            model_dir=PATHS.motion_model_dir,
        log:
            "logs/install_motion_release.log",
        benchmark:
            "benchmarks/install_motion_release.tsv"
        threads: 1
        resources:
            mem_mb=500,
            runtime=5,
        conda:
            "../../envs/motion.yaml"
        shell:
            "e2h motion install-release --config-json {params.cfg} --release-dir {params.release}"
            " --model-dir {params.model_dir} > {log} 2>&1"


rule generate_motion:
    input:
        tokenizer=PATHS.motion_model("tokenizer"),
        lm=PATHS.motion_model("lm"),
    output:
        clips=[PATHS.generated_clip(n) for n in GENERATED_CLIPS],
        robot=[PATHS.robot_generated_clip(n) for n in GENERATED_CLIPS],
    params:
        cfg=stage_config("vocabulary", "motion", "robot"),
        out_dir=PATHS.generated_clip("x").parent,
        robot_dir=PATHS.robot_generated_clip("x").parent,
    log:
        "logs/generate_motion.log",
    benchmark:
        "benchmarks/generate_motion.tsv"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=_minutes(10, 0.2, len(GENERATED_CLIPS)),
    conda:
        "../../envs/motion.yaml"
    shell:
        "e2h motion generate --config-json {params.cfg} --tokenizer {input.tokenizer}"
        " --lm {input.lm} --out-dir {params.out_dir} --robot-out-dir {params.robot_dir}"
        " --threads {threads} > {log} 2>&1"


rule evaluate_motion_generation:
    input:
        training=PATHS.motion_training_set,
        tokenizer=PATHS.motion_model("tokenizer"),
        judge=PATHS.motion_model("judge"),
        library=[PATHS.motion_library_clip(c) for c in sorted(MOTION_CLIPS)],
        generated=[PATHS.generated_clip(n) for n in GENERATED_CLIPS],
        robot_library=[PATHS.robot_clip(c) for c in sorted(MOTION_CLIPS)],
        robot_generated=[PATHS.robot_generated_clip(n) for n in GENERATED_CLIPS],
    output:
        table=report(PATHS.generation_eval, category="Motion", subcategory="Generation"),
        markdown=PATHS.generation_eval.with_suffix(".md"),
        json=PATHS.generation_eval.with_suffix(".json"),
    params:
        cfg=stage_config("vocabulary", "motion", "robot"),
    log:
        "logs/evaluate_motion_generation.log",
    benchmark:
        "benchmarks/evaluate_motion_generation.tsv"
    threads: 1
    resources:
        mem_mb=1500,
        runtime=_minutes(10, 0.05, len(MOTION_CLIPS) + len(GENERATED_CLIPS)),
    conda:
        "../../envs/motion.yaml"
    shell:
        "e2h motion evaluate-generation --config-json {params.cfg}"
        " --training-set {input.training} --tokenizer {input.tokenizer} --judge {input.judge}"
        " --library {input.library} --generated {input.generated}"
        " --robot-library {input.robot_library} --robot-generated {input.robot_generated}"
        " --out {output.table} --threads {threads} > {log} 2>&1"


rule evaluate_motion_judge:
    input:
        judge=PATHS.motion_model("judge"),
        library=[PATHS.motion_library_clip(c) for c in sorted(MOTION_CLIPS)],
    output:
        table=report(PATHS.judge_eval, category="Motion", subcategory="Judge"),
        markdown=PATHS.judge_eval.with_suffix(".md"),
        json=PATHS.judge_eval.with_suffix(".json"),
    params:
        cfg=stage_config("vocabulary", "motion"),
    log:
        "logs/evaluate_motion_judge.log",
    benchmark:
        "benchmarks/evaluate_motion_judge.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=_minutes(5, 0.02, len(MOTION_CLIPS)),
    conda:
        "../../envs/motion.yaml"
    shell:
        "e2h motion evaluate-judge --config-json {params.cfg} --judge {input.judge}"
        " --library {input.library} --out {output.table} > {log} 2>&1"


# The generation section of the per-subject report: a generated clip next to a library clip of
# the same keyword (stick-figure strips), and the held-out evaluation table.
rule motion_generation_report:
    input:
        generated=[PATHS.generated_clip(n) for n in GENERATED_CLIPS],
        library=[PATHS.motion_library_clip(c) for c in sorted(MOTION_CLIPS)],
        table=PATHS.generation_eval.with_suffix(".md"),
        table_tsv=PATHS.generation_eval,
    output:
        directory(PATHS.generation_report),
    log:
        "logs/motion_generation_report.log",
    benchmark:
        "benchmarks/motion_generation_report.tsv"
    threads: 1
    resources:
        mem_mb=800,
        runtime=10,
    conda:
        "../../envs/motion.yaml"
    shell:
        "e2h motion generation-report --generated {input.generated} --library {input.library}"
        " --table {input.table} --out {output} > {log} 2>&1"
