"""Keyword → human motion (MotionGPT-style): representation, tokenizer, LM, sampling, evaluation.

:mod:`.features` (HumanML3D-style features + normaliser), :mod:`.tokenizer` /
:mod:`.tokenizer_training` (the VQ-VAE), :mod:`.vocabulary`, :mod:`.lm` / :mod:`.lm_training`
(the text + motion-token transformer), :mod:`.generator` (text → joints), :mod:`.sampling`
(the stage's generated clips), :mod:`.training_set` (what the models train on),
:mod:`.evaluation` + :mod:`.metrics` (R-precision, FID, diversity, multimodality, MPJPE),
:mod:`.external` (clips of another text-to-motion model), :mod:`.figures`.
"""

from e2h.motion.generate.codes import code_sequences, load_tokenizer, reconstruct
from e2h.motion.generate.generator import MotionGenerator, description, generated_clip
from e2h.motion.generate.seeds import keyword_seed
from e2h.motion.models import load_torch
from e2h.motion.settings import GenerateSettings
from e2h.motion.sources import generated_names, generation_keywords

__all__ = ["GenerateSettings", "MotionGenerator", "code_sequences", "description",
           "generated_clip", "generated_names", "generation_keywords", "keyword_seed",
           "load_tokenizer", "load_torch", "reconstruct"]
