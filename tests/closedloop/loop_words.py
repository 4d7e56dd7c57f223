"""The closed-loop unit tests' shared vocabulary: three words that are their own motions, and an
attempt's fixed timing (s)."""

from __future__ import annotations

from e2h.closedloop.episode import AttemptTiming

WORDS = ["running", "jumping", "walking"]
MOTION_OF = {w: w for w in WORDS}
TIMING = AttemptTiming(fixation_s=1.5, cue_s=0.5, thinking_s=1.5, decode_s=0.01)
