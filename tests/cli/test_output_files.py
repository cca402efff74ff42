"""The files autotrans writes: the umask's mode, the picture format of the suffix, the output checks."""

from __future__ import annotations

import os
import stat

import pytest
from PIL import Image

from autotrans.cli import main
from autotrans.errors import InputError, OutputError
from autotrans.files import check_output_dir, check_output_file, image_format, save_image_atomic, write_atomic


def mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.fixture
def umask():
    def set_mask(mask: int) -> None:
        os.umask(mask)

    saved = os.umask(0o022)
    yield set_mask
    os.umask(saved)


def test_a_new_file_gets_the_mode_open_would_give_it(tmp_path, umask):
    umask(0o022)
    assert mode(write_atomic(tmp_path / "a.txt", "x")) == 0o644
    umask(0o077)
    assert mode(write_atomic(tmp_path / "b.txt", "x")) == 0o600
    with open(tmp_path / "c.txt", "w") as stream:  # what open() gives, for comparison
        stream.write("x")
    assert mode(tmp_path / "b.txt") == mode(tmp_path / "c.txt")


def test_a_replaced_file_keeps_its_mode(tmp_path, umask):
    umask(0o022)
    target = tmp_path / "script.sh"
    target.write_text("old")
    target.chmod(0o755)
    write_atomic(target, "new")
    assert target.read_text() == "new" and mode(target) == 0o755


def test_the_commands_write_0644_files(tmp_path, capsys, umask):
    umask(0o022)
    assert main(["render", "timing_demo", "-o", str(tmp_path / "t.dot")]) == 0
    assert main(["nodes", "--groot", str(tmp_path / "p.xml")]) == 0
    capsys.readouterr()
    assert mode(tmp_path / "t.dot") == mode(tmp_path / "p.xml") == 0o644


@pytest.mark.parametrize(
    ("name", "magic"),
    [
        ("x.png", b"\x89PNG"),
        ("x.jpg", b"\xff\xd8\xff"),
        ("x.JPEG", b"\xff\xd8\xff"),
        ("x.bmp", b"BM"),
        ("x.gif", b"GIF8"),
    ],
)
def test_the_suffix_names_the_picture_format(tmp_path, name, magic):
    save_image_atomic(Image.new("RGBA", (4, 3)), tmp_path / name)
    assert (tmp_path / name).read_bytes().startswith(magic)


def test_unknown_picture_suffixes_are_refused_with_the_known_ones():
    with pytest.raises(OutputError, match=r"unknown picture suffix '\.webm'.*\.png, \.jpg"):
        image_format("x.webm", "-o")
    with pytest.raises(OutputError, match="no suffix"):
        image_format("picture", "-o")


def test_grasps_dash_o_jpg_writes_a_jpeg(tmp_path, capsys, shared_data):
    picture = tmp_path / "g.jpg"
    assert main(["grasps", str(shared_data / "table_mug.pcd"), "--top", "3", "-o", str(picture)]) == 0
    capsys.readouterr()
    assert picture.read_bytes()[:3] == b"\xff\xd8\xff" and Image.open(picture).format == "JPEG"


def test_render_takes_the_format_from_the_suffix(tmp_path, capsys):
    assert main(["render", "timing_demo", "-o", str(tmp_path / "t.dot")]) == 0
    assert (tmp_path / "t.dot").read_text().startswith("digraph TimingDemo")
    assert main(["render", "timing_demo", "-o", str(tmp_path / "t.txt"), "--format", "unicode"]) == 0
    capsys.readouterr()
    assert "SubTree" in (tmp_path / "t.txt").read_text(encoding="utf-8")


def test_output_checks(tmp_path):
    (tmp_path / "file").write_text("x")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "a").write_text("x")
    assert check_output_file(tmp_path / "new" / "deeper" / "f.txt", "-o") == tmp_path / "new" / "deeper" / "f.txt"
    assert not (tmp_path / "new").exists()  # checking makes nothing
    check_output_file(tmp_path / "file", "-o")  # an existing file is replaced
    check_output_dir(tmp_path / "full", "--out")
    check_output_dir(tmp_path / "new", "--out")
    for call, message in [
        (lambda: check_output_file(tmp_path, "-o"), "is a folder"),
        (lambda: check_output_file(tmp_path / "file" / "x", "-o"), "is a file, not a folder"),
        (lambda: check_output_file("/proc/x", "-o"), "cannot write in /proc"),
        (lambda: check_output_file("", "-o"), "the file name is empty"),
        (lambda: check_output_dir(tmp_path / "file", "--out"), "is a file, not a folder"),
        (lambda: check_output_dir(tmp_path / "full", "--out", must_be_empty=True), "is not empty"),
        (lambda: check_output_dir("/proc/runs", "--out"), "cannot write in /proc"),
    ]:
        with pytest.raises(OutputError, match=message) as caught:
            call()
        assert isinstance(caught.value, InputError) and len(caught.value.problems) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "full"]  # no probe file left behind
