"""The generation report fragment: a strip per keyword, the table, clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from e2h.formats.motion_clip import save_clip
from e2h.formats.skeleton import forward_kinematics
from e2h.motion.generate.features import joints_to_clip
from e2h.motion.generate.figures import generation_fragment, generation_strip
from e2h.synth.motion import Variation, make_clip


def _clip_joints(keyword: str, **variation) -> np.ndarray:
    poses, trans = make_clip(keyword, Variation(**variation))
    return forward_kinematics(poses, trans)


def test_generation_report_fragment_draws_a_strip_per_keyword(tmp_path):
    clips = {}
    for word in ("walking", "waving"):
        joints = _clip_joints(word, duration_s=1.0)
        for kind in ("gen", "lib"):
            path = tmp_path / f"{word}_{kind}.npz"
            save_clip(joints_to_clip(joints, 30.0, word, f"{word}_{kind}"), path)
            clips[word, kind] = path
    table = tmp_path / "eval.md"
    table.write_text("| set | r_precision_top1 |\n| --- | --- |\n| generated | 0.9 |\n")
    out = generation_fragment({w: [clips[w, "gen"]] for w in ("walking", "waving")},
                              {w: clips[w, "lib"] for w in ("walking", "waving")}, table,
                              tmp_path / "fragment", n_panels=3)
    manifest = json.loads((out / "fragment.json").read_text())
    images = [i for i in manifest["items"] if i["kind"] == "image"]
    assert [i["title"] for i in images] == ["Generated: walking", "Generated: waving"]
    for item in images:
        assert (out / item["file"]).stat().st_size > 1000
    assert "| generated | 0.9 |" in (out / manifest["items"][0]["file"]).read_text()
    assert (out / images[0]["file"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = _clip_joints("walking", duration_s=0.5)
    bad[2, 3, 0] = np.nan
    with pytest.raises(ValueError, match="generated: joints contain NaN"):
        generation_strip([("generated", bad)], tmp_path / "bad.png")
    assert not (tmp_path / "bad.png").exists()
