from __future__ import annotations

import json
import os

import pytest

from chauffeurnet.atomic import atomic_dir, atomic_path, write_json_atomic, write_text_atomic


def test_the_file_appears_only_when_the_block_ends(tmp_path):
    target = tmp_path / "new" / "out.txt"
    with atomic_path(target) as tmp:
        tmp.write_text("whole")
        assert not target.exists() and tmp.parent == target.parent
    assert target.read_text() == "whole"
    assert os.listdir(target.parent) == ["out.txt"]  # no temporary left behind


def test_a_raising_writer_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = write_text_atomic(tmp_path / "state.json", "old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed mid-write")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["state.json"]


def test_suffix_and_mode(tmp_path):
    with atomic_path(tmp_path / "plot.png", suffix=".png") as tmp:
        assert tmp.name.endswith(".png")  # writers that pick the format by name
        tmp.write_bytes(b"x")
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "plot.png").stat().st_mode & 0o777 == 0o666 & ~umask


def test_json_round_trip(tmp_path):
    path = write_json_atomic(tmp_path / "a.json", {"b": [1, 2]})
    assert json.loads(path.read_text()) == {"b": [1, 2]}


def test_a_folder_appears_whole_with_the_usual_mode_or_not_at_all(tmp_path):
    target = tmp_path / "export"
    with pytest.raises(RuntimeError), atomic_dir(target) as tmp:
        (tmp / "a.txt").write_text("half")
        raise RuntimeError("killed mid-copy")
    assert os.listdir(tmp_path) == []  # neither the folder nor its temporary
    with atomic_dir(target) as tmp:
        (tmp / "sub").mkdir()
        (tmp / "sub" / "a.txt").write_text("whole")
        assert not target.exists()
    assert (target / "sub" / "a.txt").read_text() == "whole"
    assert os.listdir(tmp_path) == ["export"]
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o777 & ~umask
