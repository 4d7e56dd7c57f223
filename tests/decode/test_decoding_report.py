"""The Decoding section of the subject report, from real `e2h decode train` outputs."""

from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from e2h.decode.report import (
    CHANCE_ROW,
    ORACLE_ROW,
    DecoderResult,
    build_decoding_fragment,
    read_oracle,
    read_subject_results,
    scores_table,
    shown_decoders,
)
from e2h.errors import E2HInputError
from e2h.reporting import read_fragment

DECODERS = ("conformer", "chance")  # cheap; "chance" sits beside the chance-level row


@pytest.fixture(scope="module")
def decoder_dirs(easy_subject, easy_features, tmp_path_factory):
    """`e2h decode train` folders of sub-01: vocab 6 and 24 × DECODERS (Conformer: 2 epochs)."""
    from e2h.cli import main

    root = tmp_path_factory.mktemp("decoding")
    cfg = copy.deepcopy(easy_subject["config"])
    cfg["decoder"]["n_folds"] = 2
    cfg["decoder"]["train"]["epochs"] = 2
    cfg["results_dir"] = str(root / "results")  # MLflow artefacts go below it
    cfg["tracking"] = {**cfg.get("tracking", {}), "uri": f"sqlite:///{root / 'mlflow.db'}"}
    config_json = root / "config.json"
    config_json.write_text(json.dumps(cfg))
    npz = root / "sub-01" / "features.npz"
    npz.parent.mkdir()
    easy_features.save(npz)
    dirs = []
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("MLFLOW_TRACKING_URI", raising=False)
        for vocab in ("6", "24"):
            out_root = root / "sub-01" / f"vocab-{vocab}"
            assert main(["decode", "train", "--config-json", f"@{config_json}", "--features",
                         str(npz), "--decoders", *DECODERS, "--vocab", vocab, "--subject",
                         "01", "--out-root", str(out_root)]) == 0
            dirs += [out_root / d for d in DECODERS]
    return {"dirs": dirs, "config_json": config_json, "root": root}


@pytest.fixture()
def oracle_tsv(tmp_path):
    path = tmp_path / "oracle_accuracy.tsv"
    pd.DataFrame({"subject": ["01", "01", "02"], "vocab": ["6", "24", "6"],
                  "snr_db": [-15.0, -15.0, -20.0], "top1": [0.9, 0.7, 0.5],
                  "top3": [1.0, 0.9, 0.8], "n_trials": [60, 240, 60]}).to_csv(
        path, sep="\t", index=False)
    return path


def _metrics(folder):
    return json.loads((folder / "metrics.json").read_text())


def test_table_has_every_decoder_chance_and_the_oracle(decoder_dirs, oracle_tsv):
    results = read_subject_results("01", decoder_dirs["dirs"])
    table = scores_table(results, read_oracle(oracle_tsv, "01"))
    assert list(table["decoder"]) == [*DECODERS, ORACLE_ROW, CHANCE_ROW]
    rows = table.set_index("decoder")
    for folder in decoder_dirs["dirs"]:
        m = _metrics(folder)
        v = m["vocab"]
        assert rows.loc[m["decoder"], f"top-1 ({v} words)"] == pytest.approx(m["top1"])
        assert rows.loc[m["decoder"], f"top-3 ({v} words)"] == pytest.approx(m["top3"])
        assert rows.loc[m["decoder"], f"trials ({v} words)"] == m["n_trials"]
        assert rows.loc[m["decoder"], "split"] == m["split"]
        assert rows.loc[CHANCE_ROW, f"top-1 ({v} words)"] == pytest.approx(m["chance_top1"])
    assert rows.loc[ORACLE_ROW, "top-1 (6 words)"] == pytest.approx(0.9)  # sub-02's is 0.5
    assert rows.loc[ORACLE_ROW, "top-3 (24 words)"] == pytest.approx(0.9)
    assert rows.loc[ORACLE_ROW, "trials (24 words)"] == 240
    assert ORACLE_ROW not in list(scores_table(results)["decoder"])


def _result(decoder, vocab, top1):
    return DecoderResult(Path(f"vocab-{vocab}/{decoder}"),
                         {"decoder": decoder, "vocab": vocab, "top1": top1})


def test_shown_decoders_are_the_conformer_and_the_best_other():
    results = [_result("chance", "6", 0.2), _result("csp", "6", 0.5), _result("fbcsp", "6", 0.5),
               _result("conformer", "6", 0.3), _result("eegnet", "24", 0.9),
               _result("conformer", "24", 0.1), _result("wavelet_lda", "24", 0.4)]
    assert [(r.decoder, r.vocab) for r in shown_decoders(results, "6")] == [
        ("conformer", "6"), ("csp", "6")]  # first of a tie
    assert [(r.decoder, r.vocab) for r in shown_decoders(results, "24")] == [
        ("conformer", "24"), ("eegnet", "24")]
    assert [r.decoder for r in shown_decoders(results[:3], "6")] == ["csp"]  # no conformer


def test_cli_writes_the_decoding_fragment(decoder_dirs, oracle_tsv, tmp_path, monkeypatch):
    from e2h.cli import main

    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)  # the fixture's database
    out = tmp_path / "report_decoding"
    assert main(["decode", "report", "--config-json", f"@{decoder_dirs['config_json']}",
                 "--subject", "01", "--decoder-dirs", *map(str, decoder_dirs["dirs"]),
                 "--oracle", str(oracle_tsv), "--out", str(out)]) == 0
    manifest = read_fragment(out)
    assert manifest["title"] == "Decoding" and manifest["order"] > 25  # after preprocessing
    titles = [i["title"] for i in manifest["items"]]
    assert titles[0] == "Accuracy per decoder"
    confusions = [t for t in titles if t.startswith("Confusion matrix")]
    assert len(confusions) == 4 and sum("conformer" in t for t in confusions) == 2
    assert titles[-2:] == ["Learning curves, 6 words: conformer",
                           "Learning curves, 24 words: conformer"]
    for item in manifest["items"]:
        assert (out / item["file"]).stat().st_size > 0
    images = [out / i["file"] for i in manifest["items"] if i["kind"] == "image"]
    assert all(p.read_bytes().startswith(b"\x89PNG") for p in images)
    # the confusion figures are re-plotted, not the decode stage's PNGs
    copied = {(d / "confusion.png").read_bytes() for d in decoder_dirs["dirs"]}
    assert not copied & {p.read_bytes() for p in images[:4]}
    html = (out / manifest["items"][0]["file"]).read_text()
    for name in (*DECODERS, ORACLE_ROW, CHANCE_ROW):
        assert f"<td>{name}</td>" in html
    assert "NaN" not in html and "&lt;NA&gt;" not in html


def test_missing_metrics_json_names_the_file(decoder_dirs, tmp_path):
    broken = tmp_path / "vocab-6" / "eegnet"
    shutil.copytree(decoder_dirs["dirs"][0], broken)
    (broken / "metrics.json").unlink()
    with pytest.raises(E2HInputError) as err:
        build_decoding_fragment("01", [*decoder_dirs["dirs"], broken])
    assert err.value.path == broken / "metrics.json"
    assert str(broken / "metrics.json") in str(err.value)


def test_cli_reports_bad_input_as_one_line(decoder_dirs, tmp_path, capsys):
    from e2h.cli import main

    broken = tmp_path / "conformer"
    shutil.copytree(decoder_dirs["dirs"][0], broken)
    (broken / "metrics.json").unlink()
    minimal = json.dumps({"vocabulary": {"words": ["a", "b"], "subset6": ["a", "b"]}})
    code = main(["decode", "report", "--config-json", minimal, "--subject", "01",
                 "--decoder-dirs", str(broken), "--out", str(tmp_path / "out")])
    assert code == 2
    assert f"{broken / 'metrics.json'}: metrics.json: missing" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("filename", "field"), [
    ("metrics.json", "top1"), ("metrics.json", "split"), ("predictions.tsv", "predicted"),
    ("predictions.tsv", "p_<keyword>"), ("predictions.tsv", "predictions.tsv"),
    ("learning_curves.png", "learning_curves.png")])
def test_missing_file_field_or_column_is_named(decoder_dirs, tmp_path, filename, field):
    broken = tmp_path / "vocab-6" / "conformer"
    shutil.copytree(decoder_dirs["dirs"][0], broken)
    path = broken / filename
    if field == filename:
        path.unlink()
    elif filename == "metrics.json":
        metrics = json.loads(path.read_text())
        del metrics[field]
        path.write_text(json.dumps(metrics))
    else:
        table = pd.read_csv(path, sep="\t")
        keep = [c for c in table.columns if c != field and not (
            field == "p_<keyword>" and c.startswith("p_"))]
        table[keep].to_csv(path, sep="\t", index=False)
    with pytest.raises(E2HInputError) as err:
        build_decoding_fragment("01", [broken])
    assert (err.value.path, err.value.field) == (path, field)


def test_oracle_without_the_subject_or_a_column_is_named(decoder_dirs, oracle_tsv):
    with pytest.raises(E2HInputError, match="no row for subject '03'") as err:
        read_oracle(oracle_tsv, "03")
    assert err.value.path == oracle_tsv
    pd.read_csv(oracle_tsv, sep="\t").drop(columns="top3").to_csv(oracle_tsv, sep="\t",
                                                                 index=False)
    with pytest.raises(E2HInputError) as err:
        build_decoding_fragment("01", decoder_dirs["dirs"], oracle_tsv)
    assert err.value.field == "top3"


def test_a_folder_of_another_subject_is_refused(decoder_dirs):
    with pytest.raises(E2HInputError, match="'01', expected '02'"):
        read_subject_results("02", decoder_dirs["dirs"][:1])
