"""The decoder registry: one spec per decoder the schema allows, each buildable, and a clear
error for an unknown name."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
import yaml

from e2h.config import SCHEMA_PATH, ConfigError
from e2h.decode.models import build_estimator, build_neural, decoder_inputs, input_scaler
from e2h.decode.registry import (
    BANDS,
    COVARIANCES,
    DECODERS,
    EPOCHS,
    decoder_spec,
    decoder_specs,
    featured_decoder,
)
from e2h.decode.settings import ConformerSettings, DecoderSettings

SCHEMA_NAMES = yaml.safe_load(SCHEMA_PATH.read_text())[
    "properties"]["decoder"]["properties"]["decoders"]["items"]["enum"]


def test_every_schema_decoder_has_a_spec_and_no_other():
    assert set(DECODERS) == set(SCHEMA_NAMES)
    assert all(decoder_spec(name).name == name for name in SCHEMA_NAMES)


def test_an_unknown_decoder_is_a_config_error_naming_the_key():
    with pytest.raises(ConfigError, match=r"decoder\.decoders: unknown decoder 'nope'") as err:
        decoder_specs(["chance", "nope"])
    assert "conformer" in str(err.value)  # the known names are listed


def test_specs_name_existing_builders_and_options():
    fields = {f.name for f in dataclasses.fields(DecoderSettings)}
    for spec in DECODERS.values():
        assert callable(spec.builder()), spec.name
        assert spec.options is None or spec.options in fields, spec.name
        assert spec.input in (BANDS, EPOCHS), spec.name
    assert featured_decoder().name == "conformer"
    assert sum(spec.featured for spec in DECODERS.values()) == 1


def test_neural_decoders_and_inputs():
    assert {s.name for s in DECODERS.values() if s.neural} == {
        "conformer", "conformer_nossl", "conformer_power", "eegnet"}
    covariance = DecoderSettings()
    power = dataclasses.replace(covariance, conformer=ConformerSettings(tokenizer="power"))
    assert decoder_spec("conformer").input_of(covariance) == COVARIANCES
    assert decoder_spec("conformer_nossl").input_of(power) == BANDS
    assert decoder_spec("conformer_power").input_of(covariance) == BANDS  # always power
    assert {s.name for s in DECODERS.values() if s.input_of(covariance) == EPOCHS} == {
        "eegnet", "csp", "fbcsp", "mne_csp"}


class _Features:
    """The arrays of a features.npz of 12 trials, 4 channels, 3 bands, 128 samples at 128 Hz."""

    def __init__(self):
        rng = np.random.default_rng(0)
        self.X = rng.standard_normal((12, 4, 3)).astype(np.float32)
        self.epochs = rng.standard_normal((12, 4, 128)).astype(np.float32)
        a = rng.standard_normal((12, 3, 4, 16))
        self.cov = (a @ np.swapaxes(a, -1, -2) / 16 + np.eye(4)).astype(np.float32)
        self.rest_cov = self.cov[::-1].copy()


@pytest.mark.parametrize("name", sorted(DECODERS))
def test_every_decoder_builds_for_its_input(name):
    spec, features = decoder_spec(name), _Features()
    settings = dataclasses.replace(
        DecoderSettings(), conformer=ConformerSettings(d_model=8, n_heads=2, ffn_dim=8,
                                                       n_blocks=1, conv_kernel=3, n_filters=2))
    inputs = decoder_inputs(features, spec, settings)
    y = np.arange(12) % 3
    if spec.neural:
        scaler = input_scaler(spec, settings)
        scaled = scaler.fit(inputs).transform(inputs)
        model = build_neural(spec, scaled, 3, 128.0, settings, scaler).eval()
        with torch.no_grad():
            assert model(torch.from_numpy(scaled)).shape == (12, 3)
    else:
        model = build_estimator(spec, 3, 128.0, settings, seed=0).fit(inputs, y)
        assert model.predict_proba(inputs).shape == (12, 3)
