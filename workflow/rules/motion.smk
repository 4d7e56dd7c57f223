# Human motion in, robot motion out (synthetic keyword library / AMASS / BVH → retargeted robot
# clips). Rules are added with the motion stage; motion_targets() lists what `all` needs.

from functools import partial

from e2h.motion.sources import clip_batches, motion_clips

try:
    MOTION_CLIPS = motion_clips(config, PATHS.synth_motion_dir)
except ConfigError as err:  # one line naming the key, no traceback
    raise WorkflowError(str(err)) from None
# Clips are imported and retargeted in batches (motion.batch_size): start-up paid once per job.
MOTION_BATCHES = clip_batches(MOTION_CLIPS, config["motion"]["batch_size"])


wildcard_constraints:
    clip="[A-Za-z0-9_.-]+",


# Called by all_targets() in common.smk (a partial, not a def: snakemake --lint wants no
# functions beside rules).
motion_targets = partial(PATHS.motion_targets, sorted(MOTION_CLIPS))


rule synthesize_motion:
    output:
        [MOTION_CLIPS[c].path for c in sorted(MOTION_CLIPS)]
        if config["motion"]["source"] == "synthetic"
        else [],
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
    conda:
        "../../envs/motion.yaml"
    shell:
        "e2h synth-motion --config-json {params.cfg} --out-dir {params.out_dir} > {log} 2>&1"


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
        conda:
            "../../envs/motion.yaml"
        shell:
            "e2h import-motion --config-json {params.cfg} --batch {params.batch} > {log} 2>&1"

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
        conda:
            "../../envs/motion.yaml"
        shell:
            "e2h retarget --config-json {params.cfg} --batch {params.batch} > {log} 2>&1"


rule retarget_summary:
    input:
        [PATHS.retarget_metrics(c) for c in sorted(MOTION_CLIPS)],
    output:
        PATHS.retarget_summary,
    params:
        cfg=stage_config("vocabulary", "motion", "robot"),
    log:
        "logs/retarget_summary.log",
    benchmark:
        "benchmarks/retarget_summary.tsv"
    threads: 1
    resources:
        mem_mb=500,
    conda:
        "../../envs/motion.yaml"
    shell:
        "e2h retarget-summary --config-json {params.cfg} --metrics {input} --out {output}"
        " > {log} 2>&1"
