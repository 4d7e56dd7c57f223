# The motion library the release in this folder was trained on (at release_budget.yaml):
# the Bandai-Namco-Research-Motiondataset-1 (CC BY-NC 4.0) and the seven CMU clips (free for
# research and commercial use) in ../shared/data, and the synthetic generator for the keywords
# without recorded clips. Held out (never trained on): three whole Bandai styles (a seeded draw
# of 3 of the 14 styles other than "normal", which alone holds kick, punch, slash and dance)
# and every CMU clip.
#   snakemake --cores 2 --configfile config.yaml resources/motion/mocap_sources.yaml \
#       resources/motion/release_budget.yaml -- results/motion/generation_eval.tsv \
#       results/motion/judge_eval.tsv
motion:
  sources:
    - {kind: bvh, name: bandai, root: ../shared/data/bandai_bvh, held_out: [active, feminine, old],
       licence: CC BY-NC 4.0 (Bandai Namco Research Inc.)}
    - {kind: bvh, name: cmu, root: ../shared/data/cmu_bvh, held_out: all,
       licence: CMU Graphics Lab Motion Capture Database (free for research and commercial use)}
    - {kind: synthetic}
