"""Decoder stage (rule file ``workflow/rules/decode.smk``): cue-locked wavelet features, the
band-token Conformer and the baselines, leakage-free splits, cross-validated training, metrics,
the accuracy table and the decoding section of each subject's report."""
