"""Every path of the file contracts in one place (see the README's contract table).

Rules and library code both build paths through :class:`WorkflowPaths`, so a layout change is a
change here only.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

SYNTH_EEG_DIRNAME = "synth_eeg"
SYNTH_MOTION_DIRNAME = "synth_motion"


@dataclass(frozen=True)
class WorkflowPaths:
    results: Path
    resources: Path
    user_bids_root: Path | None

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> WorkflowPaths:
        bids_root = (config.get("eeg") or {}).get("bids_root")
        return cls(
            results=Path(config.get("results_dir", "results")),
            resources=Path(config.get("resources_dir", "resources")),
            user_bids_root=Path(bids_root) if bids_root else None,
        )

    # --- EEG data -----------------------------------------------------------------------------
    @property
    def is_synthetic(self) -> bool:
        return self.user_bids_root is None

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

    def motion_targets(self, clips: list[str]) -> list[Path]:
        """Final motion outputs: robot clips, per-clip metrics and figures, the summary."""
        return ([self.robot_clip(c) for c in clips] + [self.retarget_metrics(c) for c in clips]
                + [self.retarget_figure(c) for c in clips] + [self.retarget_summary])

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
    def generation_report(self) -> Path:
        """Report fragment of the generation stage (a strip per keyword + the eval table)."""
        return self.motion_dir / "report_generation"

    def generation_targets(self, names: list[str]) -> list[Path]:
        """Final generation outputs: generated human and robot clips, the evaluation table."""
        return ([self.generated_clip(n) for n in names]
                + [self.robot_generated_clip(n) for n in names] + [self.generation_eval])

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
    import json

    from e2h.config import config_hash
    from e2h.io_utils import atomic_path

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


def recordings(config: Mapping[str, Any], subject: str) -> list[str]:
    """Recording labels (``ses-01_task-x_run-01``) of a subject, known at DAG build."""
    paths = WorkflowPaths.from_config(config)
    if paths.is_synthetic:
        from e2h.synth.bids import TASK

        eeg = config["synth"]["eeg"]
        return [f"ses-{s:02d}_task-{TASK}_run-{r:02d}"
                for s in range(1, eeg["n_sessions"] + 1)
                for r in range(1, eeg["runs_per_session"] + 1)]
    from e2h.eeg.io import find_recordings
    from e2h.eeg.preprocess import recording_label

    return [recording_label(p) for p in
            find_recordings(paths.bids_root, subject, (config.get("eeg") or {}).get("task"))]


def synthetic_subjects(n_subjects: int) -> list[str]:
    return [f"{i:02d}" for i in range(1, n_subjects + 1)]


def subjects(config: Mapping[str, Any]) -> list[str]:
    """Subjects to process: ``eeg.subjects`` if set, else every subject of the dataset."""
    wanted = (config.get("eeg") or {}).get("subjects")
    paths = WorkflowPaths.from_config(config)
    if paths.is_synthetic:
        found = synthetic_subjects(config["synth"]["eeg"]["n_subjects"])
    else:
        from e2h.eeg.io import list_subjects

        found = list_subjects(paths.bids_root)
    if wanted is None:
        return found
    missing = sorted(set(wanted) - set(found))
    if missing:
        from e2h.config import ConfigError

        raise ConfigError(f"config key eeg.subjects: {missing} not in the dataset ({found})")
    return list(wanted)
