"""`autotrans grasps CLOUD`: the table, the JSON, the picture, every PCD encoding, and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from autotrans.cli import main
from autotrans.skills.perception.cloud_io import read_cloud, write_pcd


def test_table_mug_gives_hundreds_of_candidates_a_table_json_and_a_picture(capsys, tmp_path, shared_data):
    out_json, picture = tmp_path / "g.json", tmp_path / "g.png"
    code = main(
        ["grasps", str(shared_data / "table_mug.pcd"), "--top", "5", "--json", str(out_json), "-o", str(picture)]
    )
    out = capsys.readouterr().out
    assert code == 0
    report = json.loads(out_json.read_text())
    assert report["points"] == 104_444 and report["candidates"] >= 300
    assert len(report["grasps"]) == 50
    assert len([line for line in out.splitlines() if line[:3].strip().isdigit()]) == 5
    assert "time (s): preprocess" in out
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("encoding", ["binary", "binary_compressed"])
def test_every_pcd_encoding_detects_the_same_grasps(capsys, tmp_path, shared_data, encoding):
    cloud = read_cloud(shared_data / "table_mug.pcd")
    copy = tmp_path / f"mug_{encoding}.pcd"
    write_pcd(copy, cloud, encoding=encoding)
    results = []
    for path in (shared_data / "table_mug.pcd", copy):
        assert main(["grasps", str(path), "--json", str(tmp_path / "r.json")]) == 0
        results.append(np.array([g["position"] for g in json.loads((tmp_path / "r.json").read_text())["grasps"]]))
    capsys.readouterr()
    np.testing.assert_allclose(results[0], results[1], atol=1e-4)  # the copy stores float32


def test_bad_input_exits_2_with_one_line(capsys, tmp_path):
    broken = tmp_path / "broken.pcd"
    broken.write_text("VERSION 0.7\nFIELDS x y z\n")
    assert main(["grasps", str(broken)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"autotrans: {broken}:") and len(err.splitlines()) == 1
    good = tmp_path / "ok.pcd"
    write_pcd(good, read_cloud_like(), encoding="ascii")
    assert main(["grasps", str(good), "--viewpoint", "0,0"]) == 2
    assert "expected three numbers X,Y,Z" in capsys.readouterr().err


def read_cloud_like():
    from autotrans.interfaces import PointCloud

    return PointCloud(np.random.default_rng(0).uniform(-0.1, 0.1, (200, 3)) + [0, 0, 0.8])
