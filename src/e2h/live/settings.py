"""The ``live`` config section (``e2h live run`` / ``e2h live replay``)."""

from __future__ import annotations

from dataclasses import dataclass

from e2h.settings import section


@section("live")
@dataclass(frozen=True, kw_only=True)
class LiveSettings:
    """Streams, robustness limits (s), the decoder and strategy, the page (loopback only)."""

    stream: str = "e2h-eeg"
    marker_stream: str | None = None
    buffer_s: float = 60.0
    stall_s: float = 1.5
    max_gap_s: float = 0.05
    decoder: str = "conformer"
    vocab: str = "6"
    strategy: str = "feedback_aware"
    controller: str = "policy"
    respond: str = "simulated"
    response_timeout_s: float = 30.0
    host: str = "127.0.0.1"
    port: int = 8765
    pose_fps: int = 25

    @property
    def markers(self) -> str:
        """The marker stream's name (the replay player's annotation stream by default)."""
        return self.marker_stream or f"{self.stream}-annotations"
