# E2H: EEG → motion keyword → humanoid whole-body motion.  `snakemake --cores 2` runs the
# embedded default (synthetic data). Layout, layers and file contracts: docs/ARCHITECTURE.md.

include: "workflow/rules/common.smk"
include: "workflow/rules/synth.smk"
include: "workflow/rules/eeg.smk"
include: "workflow/rules/decode.smk"
include: "workflow/rules/motion.smk"
include: "workflow/rules/control.smk"
include: "workflow/rules/closedloop.smk"
include: "workflow/rules/report.smk"


# MLflow: one parent run per invocation that runs jobs (e2h.tracking). onstart runs in the main
# process only (spawned and cluster jobs get --no-hooks); it exports E2H_INVOCATION, which every
# job inherits (local shells and sbatch alike), so each stage run becomes the parent's child.
# With tracking.deferred the jobs leave their runs in a journal beside the store, and
# onsuccess/onerror (finish_invocation) write them before closing the parent run.
onstart:
    from e2h import tracking

    tracking.start_invocation(config, tracking.new_invocation_id())


onsuccess:
    from e2h import tracking

    tracking.finish_invocation(config, success=True)


onerror:
    from e2h import tracking

    tracking.finish_invocation(config, success=False)


rule all:
    default_target: True
    input:
        all_targets(),
