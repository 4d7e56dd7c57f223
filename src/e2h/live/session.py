"""Opening a live session: the streams, the subject's preprocessing and decoder, the robot.

Everything the loop uses was produced by the offline workflow for the subject (its
``results/eeg/sub-XX``: ICA, bad channels, features, the decoders' final models; the motion
models; the control policy), so ``e2h live run`` needs a finished workflow run of the subject and
nothing else.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from e2h.closedloop.settings import ClosedLoopSettings
from e2h.control.settings import ControlSettings
from e2h.decode.online import TrialDecoder
from e2h.decode.settings import DecoderSettings, FeatureSettings
from e2h.eeg.online import subject_preprocessor
from e2h.eeg.settings import PreprocessSettings
from e2h.errors import E2HInputError
from e2h.live.loop import LiveLoop
from e2h.live.page import FeedbackPage, PageState
from e2h.live.robot import RobotStage
from e2h.live.settings import LiveSettings
from e2h.live.stream import CueReader, EEGBuffer
from e2h.motion.retarget.figures import ROBOT_EDGES
from e2h.motion.settings import GenerateSettings, RetargetSettings
from e2h.paths import WorkflowPaths
from e2h.robot.spec import robot_spec_from_config
from e2h.settings import from_config
from e2h.vocabulary import VocabularySettings

log = logging.getLogger(__name__)

RESOLVE_TIMEOUT_S = 20.0


@dataclass
class Streams:
    eeg: Any
    markers: Any
    channels: list[str]
    sfreq: float


def open_streams(settings: LiveSettings, timeout_s: float = RESOLVE_TIMEOUT_S) -> Streams:
    """Inlets of the EEG and marker streams named in ``settings`` (waits up to ``timeout_s``)."""
    # heavy: mne_lsl loads liblsl (the live stage alone needs it)
    from mne_lsl.lsl import StreamInlet, resolve_streams

    def find(name: str):
        found = resolve_streams(timeout=timeout_s, name=name)
        if not found:
            raise E2HInputError(Path(f"lsl://{name}"), "stream",
                                f"no LSL stream named {name!r} within {timeout_s:g} s")
        return found[0]

    eeg_info, marker_info = find(settings.stream), find(settings.markers)
    eeg = StreamInlet(eeg_info, max_buffered=int(math.ceil(settings.buffer_s)))
    markers = StreamInlet(marker_info)
    eeg.open_stream(timeout=timeout_s)
    markers.open_stream(timeout=timeout_s)
    # the resolved info lacks the description; the open inlet's full info has the names
    full = eeg.get_sinfo(timeout=timeout_s)
    channels = full.get_channel_names() or [f"ch{i}" for i in range(full.n_channels)]
    return Streams(eeg=eeg, markers=markers, channels=list(channels), sfreq=eeg_info.sfreq)


@contextmanager
def open_session(config: Mapping[str, Any], subject: str, work_dir: Path,
                 release_policy: bool = True):
    """A :class:`LiveLoop` with its threads and page running; everything is stopped on exit."""
    # heavy: liblsl's clock, with the streams
    from mne_lsl.lsl import local_clock

    torch.set_num_threads(1)  # the EEG reader, the loop and the simulation share the cores
    live = from_config(LiveSettings, config)
    paths = WorkflowPaths.from_config(config)
    vocabulary = from_config(VocabularySettings, config)
    features = from_config(FeatureSettings, config)
    decoder_settings = from_config(DecoderSettings, config)
    band = tuple(from_config(PreprocessSettings, config).band)
    decoder_dir = paths.decoder_dir(subject, live.vocab, live.decoder)
    model = decoder_dir / "model.pt"
    if not model.is_file():
        raise E2HInputError(model, "live.decoder", f"no final model of {live.decoder} for "
                            f"sub-{subject}, vocabulary {live.vocab}: run the workflow first")
    streams = open_streams(live)
    pre = subject_preprocessor(paths.eeg_dir(subject), subject, band, streams.channels,
                               streams.sfreq)
    decoder = TrialDecoder.load(paths.features(subject), live.decoder, live.vocab,
                                decoder_settings, torch.load(model, weights_only=True),
                                subset6=vocabulary.subset6, seed=int(config["seed"]))
    control = from_config(ControlSettings, config)
    policy_root = paths.release_dir if release_policy else paths.control_dir
    robot = RobotStage(
        tokenizer=paths.motion_model("tokenizer"), lm=paths.motion_model("lm"),
        judge=paths.motion_model("judge"), policy_dir=policy_root / "multi",
        release=release_policy, control=control, spec=robot_spec_from_config(config),
        generate=from_config(GenerateSettings, config),
        retarget=from_config(RetargetSettings, config), controller=live.controller,
        pose_fps=live.pose_fps, work_dir=work_dir / "executions")
    state = PageState()
    names = list(robot.keypoint_names)
    state.skeleton = {"names": names, "edges": [
        [names.index(a), names.index(b)] for a, b in ROBOT_EDGES
        if a in names and b in names]}
    page = FeedbackPage(state, live.host, live.port).start()
    buffer = EEGBuffer(streams.eeg, pre, live.buffer_s, local_clock).start()
    cues = CueReader(streams.markers, local_clock).start()
    log.info("live page: %s", page.url)
    loop = LiveLoop(settings=live, features=features, keywords=decoder.keywords,
                    all_words=list(vocabulary.words), motion_of=vocabulary.word_motions(),
                    buffer=buffer, cues=cues, decoder=decoder, robot=robot, page=state,
                    clock=local_clock, work_dir=work_dir, seed=int(config["seed"]))
    loop.warm_up()
    try:
        yield loop, page
    finally:
        cues.stop()
        buffer.stop()
        page.stop()
        streams.eeg.close_stream()
        streams.markers.close_stream()


def closed_loop_budget(config: Mapping[str, Any]) -> ClosedLoopSettings:
    return from_config(ClosedLoopSettings, config)
