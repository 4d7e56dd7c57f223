"""Reading BIDS EEG: the real EEGBCI recording by config alone, and clear errors on bad input."""

from __future__ import annotations

import shutil

import numpy as np
import pandas as pd
import pytest

from e2h.eeg.io import (
    find_recording,
    find_recordings,
    keyword_events,
    list_subjects,
    normalize_channel_names,
    read_events,
    read_recording,
)
from e2h.eeg.settings import EEGSettings
from e2h.errors import E2HInputError

EEGBCI_CONFIG = EEGSettings(
    montage=None,
    keyword_map={"left_fist": "left_fist", "right_fist": "right_fist"},
    normalize_channel_names=True,
)
EEGBCI_VOCAB = ["left_fist", "right_fist", "rest"]


def test_normalize_channel_names():
    montage = ["FC5", "Fpz", "AFz", "T7", "Oz"]
    renames = normalize_channel_names(["Fc5.", "Fpz.", "Afz.", "T7..", "Oz", "X1."], montage)
    assert renames == {"Fc5.": "FC5", "Fpz.": "Fpz", "Afz.": "AFz", "T7..": "T7", "X1.": "X1"}


@pytest.mark.realdata
def test_reads_real_eegbci_by_config(eegbci_root):
    assert list_subjects(eegbci_root) == ["001"]
    paths = find_recordings(eegbci_root, "001")
    assert len(paths) == 4
    assert {p.task for p in paths} == {"motorexecution", "motorimagery"}
    rec = read_recording(paths[0], EEGBCI_CONFIG, EEGBCI_VOCAB)
    raw = rec.raw
    assert raw.info["sfreq"] == 160.0
    assert rec.line_freq == 60.0
    assert len(raw.ch_names) == 64
    assert "FC5" in raw.ch_names and not any(n.endswith(".") for n in raw.ch_names)
    positions = raw.get_montage().get_positions()["ch_pos"]
    assert all(np.isfinite(p).all() for p in positions.values())
    assert set(rec.events["keyword"]) == {"left_fist", "right_fist"}
    assert 10 <= len(rec.events) <= 20
    # fronto-central positions land where the names say (FC5: left, anterior)
    assert positions["FC5"][0] < 0 < positions["FC5"][1]


@pytest.mark.realdata
def test_one_task_only(eegbci_root):
    paths = find_recordings(eegbci_root, "001", task="motorimagery")
    assert len(paths) == 2 and all(p.task == "motorimagery" for p in paths)


def _copy_dataset(src, dst):
    shutil.copytree(src, dst)
    return dst


def test_missing_events_tsv_names_the_file(synth_dataset, tmp_path):
    root = _copy_dataset(synth_dataset["root"], tmp_path / "bids")
    path = find_recordings(root, "01")[0]
    events = path.copy().update(suffix="events", extension=".tsv")
    events.fpath.unlink()
    with pytest.raises(E2HInputError) as err:
        read_recording(path, EEGSettings(), synth_dataset["config"]["vocabulary"]["words"])
    assert err.value.path == events.fpath and err.value.field == "events.tsv"
    assert "missing" in str(err.value)


def test_malformed_events_tsv(synth_dataset, tmp_path):
    root = _copy_dataset(synth_dataset["root"], tmp_path / "bids")
    path = find_recordings(root, "01")[0]
    events = path.copy().update(suffix="events", extension=".tsv").fpath
    events.write_text("onset\tduration\tcondition\n1.0\t0.5\trunning\n")
    with pytest.raises(E2HInputError) as err:
        read_events(path)
    assert err.value.field == "trial_type"
    events.write_text("onset\tduration\ttrial_type\nsoon\t0.5\trunning\n")
    with pytest.raises(E2HInputError) as err:
        read_events(path)
    assert err.value.field == "onset"


def test_keyword_map_errors(tmp_path):
    events = pd.DataFrame({"onset": [1.0, 2.0], "duration": [0.5, 0.5],
                           "trial_type": ["rest", "rest"]})
    with pytest.raises(E2HInputError) as err:
        keyword_events(events, None, ["running"], tmp_path / "x_events.tsv")
    assert err.value.field == "trial_type" and "rest" in str(err.value)
    with pytest.raises(E2HInputError) as err:
        keyword_events(events, {"rest": "flying"}, ["running"], tmp_path / "x_events.tsv")
    assert err.value.field == "eeg.keyword_map"


def test_not_a_bids_root(tmp_path):
    with pytest.raises(E2HInputError) as err:
        list_subjects(tmp_path)
    assert err.value.field == "dataset_description"
    with pytest.raises(E2HInputError):
        list_subjects(tmp_path / "nope")


def test_find_recording_by_label(synth_dataset):
    path = find_recording(synth_dataset["root"], "01", "ses-02_task-silentspeech_run-01")
    assert path.session == "02" and path.run == "01"
    with pytest.raises(E2HInputError) as err:
        find_recording(synth_dataset["root"], "01", "ses-09_task-silentspeech_run-01")
    assert err.value.field == "recording" and "ses-09" in str(err.value)
