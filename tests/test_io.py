"""`leaper.io.atomic_path`: every artifact writer goes through it, so a failed write must leave nothing."""

import pytest

from leaper.io import atomic_path, write_text_atomic


def test_a_completed_block_replaces_the_file(tmp_path):
    target = tmp_path / "eval.json"
    target.write_text("old")
    write_text_atomic(target, "new")
    assert target.read_text() == "new" and sorted(p.name for p in tmp_path.iterdir()) == ["eval.json"]


def test_a_failed_block_keeps_the_old_file_and_removes_the_temporary(tmp_path):
    target = tmp_path / "figure.png"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".") and tmp.suffix == ".png"  # savefig picks its format from it
        tmp.write_text("half")
        raise RuntimeError("crash mid-write")
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["figure.png"]
