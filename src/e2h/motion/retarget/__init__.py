"""Human clips → robot clips: scaling, contacts, IK, smoothing/limits, grounding (one clip,
:mod:`.pipeline`), the per-clip files and metrics (:mod:`.batch`, :mod:`.metrics`,
:mod:`.figures`) and the summary table (:mod:`.summary`)."""

from e2h.motion.retarget.ik import DlsIK
from e2h.motion.retarget.metrics import clip_metrics
from e2h.motion.retarget.pipeline import Retargeted, retarget_clip
from e2h.motion.retarget.scaling import scaled_targets
from e2h.motion.settings import RetargetSettings

__all__ = ["DlsIK", "RetargetSettings", "Retargeted", "clip_metrics", "retarget_clip",
           "scaled_targets"]
