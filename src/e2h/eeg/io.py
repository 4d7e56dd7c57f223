"""Reading EEG from BIDS (synthetic or the user's own), with clear errors naming file and field.

Real data plugs in by config alone: ``eeg.bids_root``, ``eeg.task``, ``eeg.keyword_map``
(trial_type → keyword), ``eeg.montage``, ``eeg.normalize_channel_names``, ``eeg.channel_rename``
and ``eeg.line_freq``.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from e2h.eeg.settings import EEGSettings
from e2h.errors import E2HInputError

if TYPE_CHECKING:
    from mne_bids import BIDSPath

log = logging.getLogger(__name__)

RAW_EXTENSIONS = (".vhdr", ".edf", ".bdf", ".fif", ".set")
DEFAULT_MONTAGE = "colin27_1005"  # MNE 1.13 name of standard_1005


def _require_dataset(bids_root: Path) -> None:
    if not bids_root.is_dir():
        raise E2HInputError(bids_root, "eeg.bids_root", "folder does not exist")
    if not (bids_root / "dataset_description.json").is_file():
        raise E2HInputError(bids_root / "dataset_description.json", "dataset_description",
                            "missing: not a BIDS root")


def recording_label(bids_path: BIDSPath) -> str:
    """``ses-01_task-x_run-01`` style label of a recording (its entities without the subject)."""
    parts = [f"ses-{bids_path.session}" if bids_path.session else None,
             f"task-{bids_path.task}" if bids_path.task else None,
             f"acq-{bids_path.acquisition}" if bids_path.acquisition else None,
             f"run-{bids_path.run}" if bids_path.run else None]
    return "_".join(p for p in parts if p) or "rec"


def list_subjects(bids_root: Path | str) -> list[str]:
    """Subject labels (without ``sub-``) of a BIDS dataset, sorted."""
    bids_root = Path(bids_root)
    _require_dataset(bids_root)
    subjects = sorted(p.name.removeprefix("sub-") for p in bids_root.glob("sub-*") if p.is_dir())
    if not subjects:
        raise E2HInputError(bids_root, "sub-*", "no subject folders")
    return subjects


def _as_list(value: str | Sequence[str] | None) -> list[str] | None:
    if value is None:
        return None
    return [value] if isinstance(value, str) else list(value)


def find_recordings(bids_root: Path | str, subject: str,
                    task: str | Sequence[str] | None = None) -> list[BIDSPath]:
    """BIDSPaths of the subject's EEG recordings (every session, task and run), sorted."""
    from mne_bids import find_matching_paths  # heavy: e2h.workflow imports this at DAG build

    bids_root = Path(bids_root)
    _require_dataset(bids_root)
    paths = find_matching_paths(bids_root, subjects=subject, tasks=_as_list(task),
                                datatypes="eeg", suffixes="eeg", extensions=list(RAW_EXTENSIONS),
                                ignore_json=True)
    paths = [p for p in paths if "derivatives" not in Path(p.fpath).parts]
    if not paths:
        where = bids_root / f"sub-{subject}"
        raise E2HInputError(where, "eeg", f"no EEG recordings (task={task!r}, "
                                          f"extensions {', '.join(RAW_EXTENSIONS)})")
    return sorted(paths, key=lambda p: str(p.fpath))


def find_recording(bids_root: Path | str, subject: str, label: str,
                   task: str | Sequence[str] | None = None) -> BIDSPath:
    """The BIDSPath of the subject's recording labelled ``label`` (:func:`recording_label`).

    Raises:
        E2HInputError: no recording of the subject has that label.
    """
    matches = [p for p in find_recordings(bids_root, subject, task)
               if recording_label(p) == label]
    if not matches:
        raise E2HInputError(Path(bids_root) / f"sub-{subject}", "recording",
                            f"no recording labelled {label}")
    return matches[0]


def events_path(bids_path: BIDSPath) -> Path:
    """The ``*_events.tsv`` beside a recording."""
    return Path(bids_path.copy().update(suffix="events", extension=".tsv").fpath)


def read_events(bids_path: BIDSPath) -> pd.DataFrame:
    """The recording's ``*_events.tsv``; checks that it exists and has onset/duration/trial_type."""
    path = events_path(bids_path)
    if not path.is_file():
        raise E2HInputError(path, "events.tsv",
                            f"missing (needed for {Path(bids_path.fpath).name})")
    try:
        events = pd.read_csv(path, sep="\t", na_values=["n/a"], keep_default_na=False)
    except (pd.errors.ParserError, UnicodeDecodeError) as err:
        raise E2HInputError(path, "events.tsv", f"not a readable TSV ({err})") from None
    for column in ("onset", "duration", "trial_type"):
        if column not in events.columns:
            raise E2HInputError(path, column, f"column missing (have {list(events.columns)})")
    if not pd.api.types.is_numeric_dtype(events["onset"]) or events["onset"].isna().any():
        raise E2HInputError(path, "onset", "must be numbers (seconds) on every row")
    return events


def keyword_events(events: pd.DataFrame, keyword_map: Mapping[str, str] | None,
                   vocabulary: Iterable[str], source: Path | str) -> pd.DataFrame:
    """Rows of ``events`` that are keyword cues, with a ``keyword`` column added.

    ``keyword_map`` None keeps trial_types that are vocabulary words. With a map, every mapped
    trial_type is kept; a mapped keyword outside the vocabulary is an error.
    """
    vocabulary = list(vocabulary)
    trial_types = events["trial_type"].astype(str)
    if keyword_map is None:
        mapping = {t: t for t in trial_types.unique() if t in vocabulary}
    else:
        unknown = sorted(set(keyword_map.values()) - set(vocabulary))
        if unknown:
            raise E2HInputError(source, "eeg.keyword_map",
                                f"keywords {unknown} are not in vocabulary.words")
        mapping = dict(keyword_map)
    ignored = sorted(set(trial_types.unique()) - set(mapping))
    if ignored:  # expected (fixation, baseline) without a map; worth a warning with one
        log.log(logging.INFO if keyword_map is None else logging.WARNING,
                "%s: ignoring trial_types %s (not %s)", Path(source).name, ignored,
                "vocabulary words" if keyword_map is None else "in eeg.keyword_map")
    cues = events[trial_types.isin(mapping)].copy()
    if cues.empty:
        present = sorted(trial_types.unique())
        raise E2HInputError(source, "trial_type",
                            f"no keyword cues (trial_types present: {present}; map: {mapping})")
    cues["keyword"] = cues["trial_type"].astype(str).map(mapping)
    return cues


_PADDING = re.compile(r"[.\s_]+$|^[.\s_]+")


def normalize_channel_names(names: Sequence[str], montage_names: Sequence[str]) -> dict[str, str]:
    """Rename map: strip padding dots/spaces/underscores ("Fc5." → "Fc5"), then match the montage
    case-insensitively ("Fc5" → "FC5", "Fpz" → "Fpz"). Only changed names appear in the map."""
    by_lower = {m.lower(): m for m in montage_names}
    renames = {}
    for name in names:
        stripped = _PADDING.sub("", name)
        target = by_lower.get(stripped.lower(), stripped)
        if target != name:
            renames[name] = target
    return renames


@dataclass(frozen=True)
class Recording:
    """One EEG recording as read, with where it came from."""

    raw: Any  # mne.io.Raw, montage set, names normalised
    events: pd.DataFrame  # keyword cues only, with a ``keyword`` column
    path: Path
    session: str | None
    task: str | None
    run: str | None
    line_freq: float | None


def read_recording(bids_path: BIDSPath, eeg: EEGSettings, vocabulary: Sequence[str]) -> Recording:
    """Read one recording with mne-bids and apply the ``eeg`` settings (montage, channel names,
    mains frequency, keyword map); ``vocabulary`` is ``vocabulary.words``.

    Raises E2HInputError naming the file and field for a missing/malformed events.tsv, an
    unreadable data file, or events that contain no keyword cue.
    """
    import mne  # heavy: e2h.workflow imports this module at DAG build
    from mne_bids import read_raw_bids  # heavy: likewise

    fpath = Path(bids_path.fpath)
    events = read_events(bids_path)
    try:
        raw = read_raw_bids(bids_path, verbose="ERROR")
    except (OSError, ValueError, RuntimeError) as err:
        raise E2HInputError(fpath, "data", f"cannot read ({type(err).__name__}: {err})") from None

    montage_name = eeg.montage
    has_positions = raw.get_montage() is not None and montage_name is None
    montage = None if has_positions else mne.channels.make_standard_montage(
        montage_name or DEFAULT_MONTAGE)
    if eeg.normalize_channel_names:
        reference = montage.ch_names if montage is not None else raw.ch_names
        raw.rename_channels(normalize_channel_names(raw.ch_names, reference))
    rename = {k: v for k, v in (eeg.channel_rename or {}).items() if k in raw.ch_names}
    if rename:
        raw.rename_channels(rename)
    if montage is not None:
        missing = sorted(set(raw.copy().pick("eeg").ch_names) - set(montage.ch_names))
        if missing:
            log.warning("%s: channels without montage positions: %s", fpath.name, missing)
        raw.set_montage(montage, on_missing="ignore")

    line_freq = eeg.line_freq or raw.info.get("line_freq")
    if line_freq is not None:
        raw.info["line_freq"] = float(line_freq)
    cues = keyword_events(events, eeg.keyword_map, vocabulary, events_path(bids_path))
    return Recording(raw=raw, events=cues, path=fpath, session=bids_path.session,
                     task=bids_path.task, run=bids_path.run, line_freq=line_freq)
