# E2H: EEG → motion keyword → humanoid whole-body motion.  `snakemake --cores 2` runs the
# embedded default (synthetic data). Layout and file contracts: see README.md.

include: "workflow/rules/common.smk"
include: "workflow/rules/data.smk"
include: "workflow/rules/eeg.smk"
include: "workflow/rules/decode.smk"
include: "workflow/rules/motion.smk"
include: "workflow/rules/control.smk"
include: "workflow/rules/closedloop.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        all_targets(),
