"""Decoder stage: features contract, models, leakage-free splits, determinism, CLI."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from e2h.decode import scalers
from e2h.decode import train as T
from e2h.decode.baselines import EEGNet, OneVsRestCSP, fbcsp_lda
from e2h.decode.conformer import BandConformer
from e2h.decode.feature_set import FeatureSet, pack_upper, unpack_upper
from e2h.decode.features import build_features
from e2h.decode.metrics import summarize
from e2h.decode.models import decoder_inputs
from e2h.decode.registry import decoder_spec
from e2h.decode.scalers import CovarianceWhitener
from e2h.decode.settings import DecoderSettings, FeatureSettings
from e2h.decode.splits import make_folds
from e2h.decode.wavelets import band_covariances, morlet_power_fft, morlet_power_pywt
from e2h.settings import from_config


def _decoder_settings(cfg, epochs=None) -> DecoderSettings:
    """The config's decoder settings, with at most ``epochs`` training epochs when given."""
    built = from_config(DecoderSettings, cfg)
    if epochs is None:
        return built
    return dataclasses.replace(built, train=dataclasses.replace(built.train, epochs=epochs))


def _cross_validate(features, decoder, vocab, cfg, epochs=None, seed=None):
    return T.cross_validate(features, decoder, vocab, _decoder_settings(cfg, epochs),
                            subset6=cfg["vocabulary"]["subset6"],
                            seed=cfg["seed"] if seed is None else seed)


@pytest.mark.parametrize("n_times", [None, 3])
def test_conformer_output_and_reconstruction_shapes(n_times):
    model = BandConformer(n_chans=5, n_bands=6, n_outputs=4, n_times=n_times, d_model=16,
                          n_heads=2, ffn_dim=32, n_blocks=2)
    x = torch.randn(7, 5, 6, *([n_times] if n_times else []))
    assert model(x).shape == (7, 4)
    tokens, pooled = model.encode(x)
    assert tokens.shape == (7, 6, 16) and pooled.shape == (7, 16)
    assert model.band_vectors(x).shape == (7, 6, 5 * (n_times or 1))
    loss = model.reconstruction_loss(x, torch.Generator().manual_seed(0))
    assert loss.ndim == 0 and torch.isfinite(loss)
    assert model.random_mask(7).sum(dim=1).tolist() == [2] * 7  # round(0.25 * 6)


def test_covariance_conformer_shapes_and_overfit():
    torch.manual_seed(0)
    a = torch.randn(16, 6, 8, 8)
    cov = a @ a.transpose(-1, -2) / 8 + 0.1 * torch.eye(8)  # (trials, bands, ch, ch) SPD
    y = torch.arange(16) % 4
    model = BandConformer(8, 6, 4, d_model=32, n_heads=4, ffn_dim=64, n_blocks=1, dropout=0.0,
                          tokenizer="covariance", n_filters=5, pooling="flatten")
    assert model(cov).shape == (16, 4)
    assert model.band_vectors(cov).shape == (16, 6, 5)
    assert torch.isfinite(model.reconstruction_loss(cov, torch.Generator().manual_seed(0)))
    optimiser = torch.optim.AdamW(model.parameters(), lr=3e-3)
    for _ in range(150):
        loss = torch.nn.functional.cross_entropy(model(cov), y)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    model.eval()
    with torch.no_grad():
        assert float(torch.nn.functional.cross_entropy(model(cov), y)) < 0.05


def test_band_covariances_are_the_real_part_of_z_z_conjugate_transposed():
    """The two-real-products form equals the definition Re(z zᴴ)/n_times, per band."""
    rng = np.random.default_rng(1)
    z = (rng.standard_normal((2, 5, 3, 40)) + 1j * rng.standard_normal((2, 5, 3, 40)))
    expected = np.stack([[np.real(z[n, :, b] @ z[n, :, b].conj().T) / 40 for b in range(3)]
                         for n in range(2)])
    cov = band_covariances(z.astype(np.complex64))
    assert cov.shape == (2, 3, 5, 5) and cov.dtype == np.float32
    np.testing.assert_allclose(cov, expected, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(cov, np.swapaxes(cov, -1, -2))


def test_inference_from_coefficients_equals_the_covariance_path():
    rng = np.random.default_rng(0)
    analytic = (rng.standard_normal((3, 6, 4, 50)) + 1j * rng.standard_normal((3, 6, 4, 50)))
    rest = band_covariances(rng.standard_normal((3, 6, 4, 50)) + 0j)
    cov = band_covariances(analytic.astype(np.complex64))
    whitener = CovarianceWhitener(shrinkage=0.1).fit(np.stack([cov, rest], axis=1))
    model = BandConformer(6, 4, 3, d_model=16, n_heads=2, ffn_dim=32, n_blocks=1,
                          tokenizer="covariance", n_filters=3, pooling="flatten").eval()
    with torch.no_grad():
        via_cov = model(torch.from_numpy(whitener.transform(np.stack([cov, rest], axis=1))))
        via_coefficients = model.forward_from_coefficients(
            torch.from_numpy(analytic.astype(np.complex64)),
            torch.from_numpy(whitener.inverse_sqrt_), torch.from_numpy(whitener.ridge_))
    torch.testing.assert_close(via_coefficients, via_cov, rtol=1e-3, atol=1e-4)


def test_whitener_seeds_the_filters_with_the_task_direction():
    rng = np.random.default_rng(0)
    n, mixing = 6, rng.standard_normal((6, 6))
    rest = mixing @ mixing.T
    source = rng.standard_normal(n)
    task = rest + 2.0 * np.outer(source, source)  # the task adds one source over the baseline
    stacked = np.broadcast_to(np.stack([task, rest])[None, :, None], (4, 2, 3, n, n))
    whitener = CovarianceWhitener(shrinkage=0.0).fit(stacked)
    white = whitener.transform(stacked)
    assert np.linalg.eigvalsh(white[0, 0]).round(4).tolist().count(1.0) == n - 1
    w = whitener.initial_filters(1)[0] @ whitener.inverse_sqrt_[0]  # back in channel space
    cosine = abs(w @ np.linalg.solve(rest, source)) / (
        np.linalg.norm(w) * np.linalg.norm(np.linalg.solve(rest, source)))
    assert cosine > 0.999  # the matched filter rest⁻¹·source


def test_packed_covariances_round_trip():
    a = np.random.default_rng(0).standard_normal((3, 2, 5, 5)).astype(np.float32)
    sym = a + np.swapaxes(a, -1, -2)
    assert pack_upper(sym).shape == (3, 2, 15)
    np.testing.assert_array_equal(unpack_upper(pack_upper(sym)), sym)


def test_eegnet_output_shape():
    model = EEGNet(n_chans=8, n_times=100, n_outputs=3, sfreq=64.0)
    assert model(torch.randn(4, 8, 100)).shape == (4, 3)


def test_conformer_overfits_a_tiny_batch():
    torch.manual_seed(0)
    x, y = torch.randn(16, 8, 6), torch.arange(16) % 4
    model = BandConformer(8, 6, 4, d_model=32, n_heads=4, ffn_dim=64, n_blocks=1, dropout=0.0)
    optimiser = torch.optim.AdamW(model.parameters(), lr=3e-3)
    first = None
    for _ in range(150):
        loss = torch.nn.functional.cross_entropy(model(x), y)
        first = first if first is not None else float(loss.detach())
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    model.eval()
    with torch.no_grad():
        final = float(torch.nn.functional.cross_entropy(model(x), y))
    assert first > 1.0 and final < 0.05


def test_fft_and_pywt_wavelets_agree_up_to_a_band_constant():
    rng = np.random.default_rng(1)
    x = rng.standard_normal((6, 3, 400))
    freqs = np.geomspace(5, 40, 5)
    a = np.log(morlet_power_fft(x, 125.0, freqs, 5.0)[..., 100:300].mean(-1))
    b = np.log(morlet_power_pywt(x, 125.0, freqs, 5.0)[..., 100:300].mean(-1))
    a, b = a - a.mean(axis=(0, 1)), b - b.mean(axis=(0, 1))
    assert np.corrcoef(a.ravel(), b.ravel())[0, 1] > 0.999


def test_fft_wavelet_power_of_a_sinusoid():
    t = np.arange(500) / 125.0
    power = morlet_power_fft(3.0 * np.sin(2 * np.pi * 10 * t), 125.0, np.array([10.0, 30.0]),
                             6.0)
    assert power[0, 250] == pytest.approx(9.0, rel=0.02)
    assert power[1, 250] < 0.01


@settings(max_examples=40, deadline=None)
@given(n_classes=st.integers(2, 5), per_class=st.integers(2, 9), n_sessions=st.integers(1, 3),
       n_folds=st.integers(2, 6), val_fraction=st.floats(0.0, 0.5), seed=st.integers(0, 10**6),
       split=st.sampled_from(["auto", "trial"]))
def test_splits_never_share_a_trial(n_classes, per_class, n_sessions, n_folds, val_fraction,
                                    seed, split):
    rng = np.random.default_rng(seed)
    y = np.repeat(np.arange(n_classes), per_class)
    sessions = rng.integers(0, n_sessions, len(y)).astype(str)
    trial_ids = np.array([f"trial-{i:04d}" for i in rng.permutation(len(y))])
    folds = make_folds(y, sessions, n_folds, split, val_fraction, seed)
    tested = np.concatenate([f.test for f in folds])
    assert sorted(tested.tolist()) == list(range(len(y)))  # every trial tested exactly once
    for fold in folds:
        train, val, test = (set(trial_ids[i]) for i in (fold.train, fold.val, fold.test))
        assert not train & test and not val & test and not train & val
        assert len(train | val | test) == len(y)
        if split == "auto" and len(np.unique(sessions)) >= 2:
            assert len(np.unique(sessions[fold.test])) == 1
            assert sessions[fold.test][0] not in set(sessions[fold.train])


def test_features_follow_the_contract(easy_features, easy_subject, tmp_path):
    cfg = easy_subject["config"]
    fs = easy_features
    n = len(easy_subject["events"])
    n_ch = easy_subject["raw"].copy().pick("eeg", exclude="bads").info["nchan"]
    assert fs.X.dtype == np.float32 and fs.X.shape == (n, n_ch, cfg["features"]["n_bands"])
    assert np.isfinite(fs.X).all()
    assert fs.epochs.dtype == np.float32 and fs.epochs.shape[:2] == (n, n_ch)
    assert fs.epochs.shape[2] == round((cfg["features"]["tmax"] - cfg["features"]["tmin"])
                                       * fs.epochs_sfreq)
    assert len(set(fs.trial_id)) == n and set(fs.session) == {"01", "02"}
    assert list(fs.keywords) == cfg["vocabulary"]["words"]
    assert np.all(np.diff(fs.band_freqs) > 0) and fs.band_freqs[0] >= cfg["features"]["fmin"]
    n_bands = cfg["features"]["n_bands"]
    for cov in (fs.cov, fs.rest_cov):
        assert cov.dtype == np.float32 and cov.shape == (n, n_bands, n_ch, n_ch)
        np.testing.assert_allclose(cov, np.swapaxes(cov, -1, -2))
        assert np.linalg.eigvalsh(cov[:3].astype(np.float64)).min() > -1e-3  # PSD
    # The diagonal is the band power the wavelet features average: the same numbers.
    power = np.log10(np.diagonal(fs.cov, axis1=-2, axis2=-1) + 1e-12)
    np.testing.assert_allclose(np.swapaxes(power, 1, 2), fs.X, atol=1e-3)
    path = tmp_path / "features.npz"
    fs.save(path)
    keys = set(np.load(path).files)
    assert {"X", "y", "trial_id", "session", "keywords", "ch_names", "band_freqs",
            "epochs", "cov_triu", "rest_cov_triu"} <= keys
    again = FeatureSet.load(path)
    np.testing.assert_array_equal(again.X, fs.X)
    np.testing.assert_array_equal(again.y, fs.y)
    np.testing.assert_array_equal(again.cov, fs.cov)


def test_time_binned_features_have_a_time_axis(easy_subject):
    cfg = easy_subject["config"]
    binned = dataclasses.replace(from_config(FeatureSettings, cfg), n_time_bins=3,
                                 save_epochs=False)
    fs = build_features(easy_subject["raw"], easy_subject["events"].iloc[:10], binned,
                        cfg["vocabulary"]["words"])
    assert fs.X.shape == (10, fs.X.shape[1], cfg["features"]["n_bands"], 3)
    assert fs.epochs is None


@pytest.mark.parametrize("decoder, scaler", [("conformer", "CovarianceWhitener"),
                                             ("conformer_power", "ChannelBandStandardizer")])
def test_normalisation_is_fitted_on_training_trials_only(easy_features, easy_subject,
                                                         monkeypatch, decoder, scaler):
    cfg = easy_subject["config"]
    fitted = []
    cls = getattr(scalers, scaler)
    original = cls.fit

    def spy(self, X, y=None):
        fitted.append((X.copy(), None if y is None else y.copy()))
        return original(self, X, y)

    monkeypatch.setattr(cls, "fit", spy)
    _cross_validate(easy_features, decoder, "24", cfg, epochs=1)
    folds = make_folds(easy_features.y, easy_features.session, cfg["decoder"]["n_folds"],
                       cfg["decoder"]["split"], cfg["decoder"]["val_fraction"], cfg["seed"])
    assert len(fitted) == len(folds)
    inputs = decoder_inputs(easy_features, decoder_spec(decoder), _decoder_settings(cfg))
    min_val = cfg["decoder"]["train"]["min_val_trials"]
    for (X, y), fold in zip(fitted, folds, strict=True):
        # Training trials only (with the validation trials where too few to stop on).
        train = fold.train if len(fold.val) >= min_val else np.sort(
            np.concatenate([fold.train, fold.val]))
        np.testing.assert_array_equal(X, inputs[train])
        np.testing.assert_array_equal(y, easy_features.y[train])
        assert not np.isin(train, fold.test).any()


def test_six_word_run_sees_only_six_classes(easy_features, easy_subject, monkeypatch):
    cfg = easy_subject["config"]
    outputs = []
    original = T.build_member

    def spy(spec, inputs, n_outputs, sfreq, settings, scaler=None):
        outputs.append((n_outputs, len(inputs)))
        return original(spec, inputs, n_outputs, sfreq, settings, scaler)

    monkeypatch.setattr(T, "build_member", spy)
    predictions = _cross_validate(easy_features, "eegnet", "6", cfg, epochs=1)
    subset = cfg["vocabulary"]["subset6"]
    assert [c.removeprefix("p_") for c in predictions.columns if c.startswith("p_")] == subset
    assert set(predictions["true"]) == set(subset)
    n6 = int(np.isin(easy_features.keywords[easy_features.y], subset).sum())
    assert len(predictions) == n6 and {n for n, _ in outputs} == {6}
    assert all(0 < m < n6 for _, m in outputs)  # built on a fold of the 6-word trials only


def test_same_seed_same_predictions(easy_features, easy_subject):
    cfg = easy_subject["config"]
    a = _cross_validate(easy_features, "conformer", "6", cfg, epochs=3)
    b = _cross_validate(easy_features, "conformer", "6", cfg, epochs=3)
    pd.testing.assert_frame_equal(a, b)
    c = _cross_validate(easy_features, "conformer", "6", cfg, epochs=3, seed=cfg["seed"] + 1)
    assert not np.allclose(a.filter(like="p_").to_numpy(), c.filter(like="p_").to_numpy())


def test_every_trial_is_predicted_once_by_a_model_that_never_saw_it(easy_features,
                                                                    easy_subject):
    predictions = _cross_validate(easy_features, "chance", "24", easy_subject["config"])
    assert sorted(predictions["trial_id"]) == sorted(easy_features.trial_id)
    folds = predictions.groupby("fold")["session"].unique()
    assert all(len(s) == 1 for s in folds)  # two sessions → leave-one-session-out
    np.testing.assert_allclose(predictions.filter(like="p_").sum(axis=1), 1.0)


def test_a_decoder_beats_chance_on_an_easy_subject(easy_features, easy_subject):
    scores = summarize(_cross_validate(easy_features, "wavelet_lda", "24",
                                       easy_subject["config"]))
    assert scores["top1"] > 3 * scores["chance_top1"]
    assert scores["top3"] > 2 * scores["chance_top3"]


def test_cli_features_decode_and_accuracy_table(easy_subject, tmp_path, mlflow_uri):
    from e2h.cli import main

    cfg = easy_subject["config"]
    raw_path, events_path = tmp_path / "sub-01_clean_raw.fif", tmp_path / "events.tsv"
    easy_subject["raw"].save(raw_path, verbose="ERROR")
    easy_subject["events"].to_csv(events_path, sep="\t", index=False)
    config_json = tmp_path / "config.json"
    config_json.write_text(json.dumps(cfg))
    npz = tmp_path / "sub-01" / "features.npz"
    assert main(["decode", "features", "--config-json", f"@{config_json}", "--raw", str(raw_path),
                 "--events", str(events_path), "--out", str(npz)]) == 0
    root = tmp_path / "sub-01" / "vocab-6"
    assert main(["decode", "train", "--config-json", f"@{config_json}", "--features", str(npz),
                 "--decoders", "wavelet_lda", "chance", "--vocab", "6",
                 "--out-root", str(root)]) == 0
    out = root / "wavelet_lda"
    for decoder in ("wavelet_lda", "chance"):  # one job, a folder per decoder
        for name in ("model.pt", "predictions.tsv", "metrics.json", "confusion.tsv",
                     "confusion.png", "learning_curves.png"):
            assert (root / decoder / name).is_file(), (decoder, name)
    state = torch.load(out / "model.pt", weights_only=True)
    assert any(k.endswith("coef_") for k in state)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["subject"] == "01" and metrics["n_classes"] == 6
    assert metrics["p_top1"] < 0.05  # the easy subject is decodable
    chance = json.loads((root / "chance" / "metrics.json").read_text())
    assert chance["p_top1"] > metrics["p_top1"]
    oracle = tmp_path / "oracle.tsv"
    pd.DataFrame({"subject": ["01"], "vocab": ["6"], "top1": [0.9], "top3": [1.0]}).to_csv(
        oracle, sep="\t", index=False)
    table_path = tmp_path / "accuracy_table.tsv"
    rendered, pooled = tmp_path / "accuracy_table.md", tmp_path / "pooled"
    assert main(["decode", "accuracy-table", "--predictions", str(out / "predictions.tsv"),
                 "--oracle", str(oracle), "--out", str(table_path), "--rendered", str(rendered),
                 "--pooled-dir", str(pooled)]) == 0
    table = pd.read_csv(table_path, sep="\t")
    assert list(table["decoder"]) == ["wavelet_lda", "wavelet_lda", "oracle", "oracle"]
    assert table.loc[0, "sub-01"] == pytest.approx(metrics["top1"], abs=1e-4)
    assert {"mean", "sd"} <= set(table.columns)
    markdown = rendered.read_text().splitlines()
    assert markdown[0] == "| decoder | row | sub-01 | mean ± sd |"
    assert f"| {100 * metrics['top1']:.2f} |" in markdown[2]
    confusion = pd.read_csv(pooled / "vocab-6_wavelet_lda.tsv", sep="\t", index_col=0)
    assert confusion.to_numpy().sum() == metrics["n_trials"]
    assert (pooled / "vocab-6_wavelet_lda.png").is_file()


def test_decode_rejects_an_unknown_decoder(easy_features, tmp_path, easy_subject):
    from e2h.cli import main

    npz = tmp_path / "features.npz"
    easy_features.save(npz)
    assert main(["decode", "train", "--config-json", json.dumps(easy_subject["config"]),
                 "--features", str(npz), "--decoders", "chance", "nope", "--vocab", "6",
                 "--out-root", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()  # refused before any decoder ran


def test_feature_subset_cuts_every_per_trial_array(easy_features):
    keep = easy_features.y < 3
    part = easy_features.subset(keep)
    assert len(part.y) == int(keep.sum()) == len(part.trial_id) == len(part.X)
    assert part.epochs.shape[0] == part.cov.shape[0] == part.rest_cov.shape[0] == len(part.y)
    assert part.keywords is easy_features.keywords  # per-recording fields are shared


def test_one_vs_rest_csp_finds_each_class_channel():
    """Class k has extra variance on channel k: every class's filters load on its channel, the
    features are K · n_components log-powers, and the FBCSP pipeline separates the classes."""
    rng = np.random.default_rng(0)
    n_classes, n_chans = 5, 8
    y = np.repeat(np.arange(n_classes), 12)
    X = rng.normal(size=(len(y), n_chans, 100))
    for k in range(n_classes):
        X[y == k, k] *= 3.0
    csp = OneVsRestCSP(n_components=2).fit(X, y)
    assert csp.transform(X).shape == (len(y), n_classes * 2)
    for k in range(n_classes):
        top = csp.filters_[2 * k]  # the filter with most of class k's variance
        assert int(np.argmax(np.abs(top))) == k
    model = fbcsp_lda([[1.0, 40.0]], 100.0, 2).fit(X[::2], y[::2])
    assert (model.predict(X[1::2]) == y[1::2]).mean() > 0.9


def test_an_ensemble_averages_networks_trained_from_their_own_seeds(easy_features,
                                                                     easy_subject):
    from e2h.decode.online import TrialDecoder

    cfg = easy_subject["config"]
    subset6, seed = cfg["vocabulary"]["subset6"], cfg["seed"]
    single = _decoder_settings(cfg, epochs=1)
    pair = dataclasses.replace(single, train=dataclasses.replace(single.train, ensemble=2))
    one = T.fit_final(easy_features, "conformer", "6", single, subset6=subset6, seed=seed)
    two = T.fit_final(easy_features, "conformer", "6", pair, subset6=subset6, seed=seed)
    networks = [k for k in one if not k.startswith("input_")]
    assert networks and all(torch.equal(two[f"members.0.{k}"], one[k]) for k in networks)
    assert not all(torch.equal(two[f"members.1.{k}"], one[k]) for k in networks)

    def loaded(settings, state):
        return TrialDecoder.load(easy_features, "conformer", "6", settings, state,
                                 subset6=subset6, seed=seed).predict_proba(easy_features)

    member = {k: v for k, v in two.items() if not k.startswith("members.")}
    means = [loaded(single, member | {k: two[f"members.{m}.{k}"] for k in networks})
             for m in range(2)]
    np.testing.assert_allclose(loaded(pair, two), (means[0] + means[1]) / 2, atol=1e-6)
    np.testing.assert_allclose(loaded(single, one), means[0], atol=1e-6)
    held_out = T.cross_validate(easy_features, "conformer", "6", pair, subset6=subset6,
                                seed=seed)
    np.testing.assert_allclose(held_out.filter(like="p_").sum(axis=1), 1.0, atol=1e-6)
