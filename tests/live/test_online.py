"""The causal preprocessing is the offline chain: the spatial map read off MNE's own
interpolation, average reference and ICA equals applying them; the filters carry state across
chunks."""

from __future__ import annotations

import mne
import numpy as np
import pytest
from scipy.signal import sosfilt

from e2h.eeg.online import causal_filter, spatial_map, stream_indices


@pytest.fixture(scope="module")
def fitted():
    montage = mne.channels.make_standard_montage("standard_1020")
    names = ["Fp1", "Fp2", "F3", "F4", "C3", "C4", "P3", "P4", "O1", "O2", "Cz", "Pz"]
    info = mne.create_info(names, 100.0, "eeg")
    info.set_montage(montage)
    rng = np.random.default_rng(1)
    data = rng.normal(size=(len(names), 3000)) * 1e-5
    raw = mne.io.RawArray(data, info, verbose=False)
    ica = mne.preprocessing.ICA(n_components=5, random_state=0, max_iter=200)
    ica.fit(raw.copy().filter(1.0, 40.0, verbose=False), verbose=False)
    ica.exclude = [1, 3]
    return info, ica, data


def test_the_spatial_map_equals_mne_interpolation_reference_and_ica(fitted):
    info, ica, data = fitted
    bads = ["C3"]
    spatial, offset = spatial_map(info, bads, ica)
    raw = mne.io.RawArray(data.copy(), info.copy(), verbose=False)
    raw.info["bads"] = bads
    raw.interpolate_bads(reset_bads=True, verbose=False)
    raw.set_eeg_reference("average", projection=False, verbose=False)
    ica.apply(raw, verbose=False)
    assert np.allclose(spatial @ data + offset[:, None], raw.get_data(), atol=1e-12)


def test_causal_filtering_is_the_same_in_chunks_as_at_once():
    sos = causal_filter(250.0, (0.5, 45.0), (50.0,))
    x = np.random.default_rng(2).normal(size=(3, 2500))
    whole = sosfilt(sos, x, axis=1)
    zi = np.zeros((len(sos), 3, 2))
    parts = []
    for first in range(0, 2500, 37):
        y, zi = sosfilt(sos, x[:, first:first + 37], axis=1, zi=zi)
        parts.append(y)
    assert np.allclose(np.concatenate(parts, axis=1), whole)


def test_stream_channels_are_found_by_normalised_name():
    assert list(stream_indices(["Fc5.", "Cz..", "X"], ["FC5", "Cz"])) == [0, 1]
    with pytest.raises(ValueError, match="lacks channels"):
        stream_indices(["Fc5."], ["FC5", "Pz"])
