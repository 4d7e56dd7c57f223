"""Every path of the file contracts in one place (see docs/ARCHITECTURE.md's contract table).

Rules and library code both build paths through :class:`WorkflowPaths`, so a layout change is a
change here only. This module sits in the base layer: it knows names, never stage code.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from e2h.config import REPO_ROOT, config_hash
from e2h.io_utils import atomic_path

SYNTH_EEG_DIRNAME = "synth_eeg"
SYNTH_MOTION_DIRNAME = "synth_motion"
SYNTH_TASK = "silentspeech"  # the BIDS task of the synthetic recordings
NOT_GIVEN = object()


def _optional_path(config: Mapping[str, Any], section: str, key: str) -> Path | None | object:
    if section not in config:
        return NOT_GIVEN
    value = config[section][key]
    return Path(value) if value else None


@dataclass(frozen=True)
class WorkflowPaths:
    """The contract paths of one run.

    ``user_bids_root`` / ``user_release_dir`` are ``eeg.bids_root`` / ``control.release_dir``;
    a job whose config was given without that section (see ``stage_config`` in common.smk) gets
    :data:`NOT_GIVEN` there, and using a path that depends on it raises instead of guessing.
    """

    results: Path
    resources: Path
    user_bids_root: Path | None | object = None
    user_release_dir: Path | None | object = None

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> WorkflowPaths:
        """Paths of a validated config or of a job's config sections."""
        return cls(
            results=Path(config["results_dir"]),
            resources=Path(config["resources_dir"]),
            user_bids_root=_optional_path(config, "eeg", "bids_root"),
            user_release_dir=_optional_path(config, "control", "release_dir"),
        )

    def _given(self, value: Any, key: str) -> Path | None:
        if value is NOT_GIVEN:
            raise RuntimeError(f"this job's configuration has no {key.split('.')[0]} section, "
                               f"so the paths that depend on {key} are unknown to it")
        return value

    # --- EEG data -----------------------------------------------------------------------------
    @property
    def is_synthetic(self) -> bool:
        return self._given(self.user_bids_root, "eeg.bids_root") is None

    @property
    def synth_bids_root(self) -> Path:
        return self.resources / SYNTH_EEG_DIRNAME

    @property
    def bids_root(self) -> Path:
        return self.synth_bids_root if self.is_synthetic else self.user_bids_root

    def bids_subject_dir(self, subject: str) -> Path:
        return self.bids_root / f"sub-{subject}"

    @property
    def bids_dataset_description(self) -> Path:
        return self.bids_root / "dataset_description.json"

    @property
    def synth_truth_root(self) -> Path:
        return self.synth_bids_root / "derivatives" / "synth"

    def synth_truth_dir(self, subject: str) -> Path:
        return self.synth_truth_root / f"sub-{subject}"

    def synth_truth_file(self, subject: str) -> Path:
        return self.synth_truth_dir(subject) / f"sub-{subject}_truth.json"

    @property
    def synth_oracle_table(self) -> Path:
        return self.synth_truth_root / "oracle_accuracy.tsv"

    # --- per-stage results --------------------------------------------------------------------
    def data_report_dir(self, subject: str) -> Path:
        return self.results / "data" / f"sub-{subject}" / "report"

    def eeg_dir(self, subject: str) -> Path:
        return self.results / "eeg" / f"sub-{subject}"

    def prep_run(self, subject: str, recording: str, suffix: str) -> Path:
        """Preprocessed run files; ``suffix`` is raw.fif, events.tsv or summary.json."""
        return (self.eeg_dir(subject) / "runs"
                / f"sub-{subject}_{recording}_proc-prep_{suffix}")

    def preprocess_outputs(self, subject: str) -> dict[str, Path]:
        return preprocess_outputs(self.eeg_dir(subject), subject)

    def preprocess_validation(self, subject: str) -> Path:
        return self.eeg_dir(subject) / "preprocess_validation.json"

    def preprocess_validation_report(self, subject: str) -> Path:
        return self.eeg_dir(subject) / "report_validation"

    @property
    def preprocess_validation_table(self) -> Path:
        return self.results / "eeg" / "preprocess_validation.tsv"

    def features(self, subject: str) -> Path:
        return self.eeg_dir(subject) / "features.npz"

    def vocab_dir(self, subject: str, vocab: str) -> Path:
        """Decoder results of one subject × vocabulary ("6" / "24"), a folder per decoder."""
        return self.eeg_dir(subject) / f"vocab-{vocab}"

    def decoder_dir(self, subject: str, vocab: str, decoder: str) -> Path:
        return self.vocab_dir(subject, vocab) / decoder

    def decoding_report(self, subject: str) -> Path:
        """Report fragment of the decoder stage (accuracies, confusion, learning curves)."""
        return self.eeg_dir(subject) / "report_decoding"

    @property
    def accuracy_table(self) -> Path:
        return self.results / "eeg" / "accuracy_table.tsv"

    @property
    def pooled_confusion_dir(self) -> Path:
        """Confusion matrices pooled over subjects, per vocabulary × decoder."""
        return self.results / "eeg" / "confusion_pooled"

    def subject_report(self, subject: str) -> Path:
        return self.results / "reports" / f"sub-{subject}.html"

    # --- motion (human clips → robot clips) ---------------------------------------------------
    @property
    def synth_motion_dir(self) -> Path:
        return self.resources / SYNTH_MOTION_DIRNAME

    @property
    def motion_dir(self) -> Path:
        return self.results / "motion"

    def motion_library_clip(self, clip: str) -> Path:
        return self.motion_dir / "library" / f"{clip}.npz"

    def robot_clip(self, clip: str) -> Path:
        return self.motion_dir / "robot" / f"{clip}.npz"

    def retarget_metrics(self, clip: str) -> Path:
        return self.motion_dir / "metrics" / f"{clip}.json"

    def retarget_figure(self, clip: str) -> Path:
        return self.motion_dir / "figures" / f"{clip}.png"

    @property
    def retarget_summary(self) -> Path:
        return self.motion_dir / "retarget_summary.tsv"

    @property
    def library_summary(self) -> Path:
        """Per keyword its recorded (train / held-out) and synthetic clips; the per-clip
        provenance table is ``library_clips.tsv`` beside it."""
        return self.motion_dir / "library_summary.tsv"

    @property
    def library_clips_table(self) -> Path:
        return self.motion_dir / "library_clips.tsv"

    def motion_targets(self, clips: list[str]) -> list[Path]:
        """Final motion outputs: robot clips, per-clip metrics and figures, the summaries."""
        return ([self.robot_clip(c) for c in clips] + [self.retarget_metrics(c) for c in clips]
                + [self.retarget_figure(c) for c in clips]
                + [self.retarget_summary, self.library_summary, self.library_clips_table])

    # --- motion generation (keyword → human motion → robot) ----------------------------------
    @property
    def motion_model_dir(self) -> Path:
        return self.motion_dir / "model"

    @property
    def motion_training_set(self) -> Path:
        """Training clips of the generation models (joints, lengths, keywords, names)."""
        return self.motion_model_dir / "training_clips.npz"

    def motion_model(self, name: str) -> Path:
        """``tokenizer``, ``lm`` or ``judge`` model file (torch, weights_only loadable)."""
        return self.motion_model_dir / f"{name}.pt"

    def motion_model_summary(self, name: str) -> Path:
        return self.motion_model_dir / f"{name}.json"

    def generated_clip(self, name: str) -> Path:
        """A generated human clip ``{keyword}_{k}`` (common clip format, source generated)."""
        return self.motion_dir / "generated" / f"{name}.npz"

    def robot_generated_clip(self, name: str) -> Path:
        return self.motion_dir / "robot_generated" / f"{name}.npz"

    @property
    def generation_eval(self) -> Path:
        """Real vs reconstruction vs generated table (.tsv; .md and .json beside it)."""
        return self.motion_dir / "generation_eval.tsv"

    @property
    def judge_eval(self) -> Path:
        """The judge on the held-out library clips (.tsv per clip; .md and .json beside it)."""
        return self.motion_dir / "judge_eval.tsv"

    @property
    def generation_report(self) -> Path:
        """Report fragment of the generation stage (a strip per keyword + the eval table)."""
        return self.motion_dir / "report_generation"

    def generation_targets(self, names: list[str]) -> list[Path]:
        """Final generation outputs: generated human and robot clips, the evaluation table."""
        return ([self.generated_clip(n) for n in names]
                + [self.robot_generated_clip(n) for n in names] + [self.generation_eval,
                                                                   self.judge_eval])

    # --- control ------------------------------------------------------------------------------
    @property
    def control_dir(self) -> Path:
        return self.results / "control"

    @property
    def release_dir(self) -> Path:
        """``control.release_dir``, or the release checkpoints committed with the code
        (``<repository>/resources/policies``, whatever the working directory of the run)."""
        return (self._given(self.user_release_dir, "control.release_dir")
                or REPO_ROOT / "resources" / "policies")

    # --- closed loop ----------------------------------------------------------------------------
    @property
    def closedloop_dir(self) -> Path:
        return self.results / "closedloop"

    @property
    def executions_table(self) -> Path:
        """Measured executions of the generated clips (policy in MuJoCo + judge verdict)."""
        return self.closedloop_dir / "executions.tsv"

    @property
    def executions_dir(self) -> Path:
        """Executed robot trajectories (one npz per clip × rollout)."""
        return self.closedloop_dir / "executions"

    @property
    def generation_latency(self) -> Path:
        return self.closedloop_dir / "generation_latency.json"

    def closed_loop(self, subject: str, vocab: str, strategy: str) -> Path:
        return self.closedloop_dir / f"sub-{subject}_vocab-{vocab}_{strategy}.json"

    def fresh_trials(self, subject: str, vocab: str) -> Path:
        """A synthetic subject's fresh trials of one vocabulary (``e2h closedloop fresh``)."""
        return self.closedloop_dir / f"sub-{subject}" / f"fresh_vocab-{vocab}.tsv"

    @property
    def closed_loop_summary(self) -> Path:
        """summary.tsv (+ .md, and success_vs_budget.png beside it)."""
        return self.closedloop_dir / "summary.tsv"

    @property
    def closed_loop_curve(self) -> Path:
        return self.closedloop_dir / "success_vs_budget.png"

    def closed_loop_report(self, subject: str) -> Path:
        """Report fragment of the closed loop (summary, curves, renders of attempts)."""
        return self.closedloop_dir / f"sub-{subject}" / "report"

    @property
    def summary_report(self) -> Path:
        return self.results / "reports" / "summary.html"

    @property
    def stage_config_dir(self) -> Path:
        """The configuration each job was given (JSON files named by content hash)."""
        return self.results / "configs"

    @property
    def mlflow_db(self) -> Path:
        return self.results / "mlflow.db"


def write_stage_config(sections: Mapping[str, Any], folder: Path) -> Path:
    """``folder/stage-<hash>.json`` holding ``sections`` (written once; the name is the content
    hash, so an existing file already holds exactly this)."""
    path = Path(folder) / f"stage-{config_hash(sections)}.json"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            tmp.write_text(json.dumps(sections, sort_keys=True, indent=1) + "\n")
    return path


def preprocess_outputs(eeg_dir: Path, subject: str) -> dict[str, Path]:
    """The cleaning stage's outputs of one subject (names of the architecture's contract)."""
    return {"clean": eeg_dir / f"sub-{subject}_clean_raw.fif",
            "events": eeg_dir / f"sub-{subject}_clean_events.tsv",
            "ica": eeg_dir / "ica.fif", "labels": eeg_dir / "ica_labels.tsv",
            "summary": eeg_dir / "preprocess_summary.json", "report": eeg_dir / "report"}


def synthetic_subjects(n_subjects: int) -> list[str]:
    """Labels of the synthetic subjects: 01, 02, ..."""
    return [f"{i:02d}" for i in range(1, n_subjects + 1)]
