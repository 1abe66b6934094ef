"""core.files: atomic writes that name their target, the writability check, manifests."""

from __future__ import annotations

import errno
import json
import os

import pytest

from inertial_dr.core.files import (atomic_write, atomic_write_text, check_writable, file_digest, manifest_matches,
                                    write_manifest)


def _no_space(f):
    f.write(b"partial")
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_full_disk_names_the_target_and_leaves_the_old_file(tmp_path):
    target = tmp_path / "table.json"
    target.write_text("old")
    with pytest.raises(OSError) as info:
        atomic_write(target, _no_space)
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(target)
    assert [p.name for p in tmp_path.iterdir()] == ["table.json"] and target.read_text() == "old"


def test_an_unwritable_folder_names_the_target_not_the_temporary_file(tmp_path):
    (tmp_path / "file").write_text("")
    target = tmp_path / "file" / "out.json"  # a folder that is a file
    for call in (lambda: atomic_write_text(target, "x"), lambda: check_writable(target)):
        with pytest.raises(OSError) as info:
            call()
        assert info.value.errno == errno.ENOTDIR and info.value.filename == str(target)


def test_check_writable_creates_the_folder_and_leaves_nothing_else(tmp_path):
    target = tmp_path / "new" / "run.npz"
    assert check_writable(target) == target
    assert target.parent.is_dir() and list(target.parent.iterdir()) == []
    with pytest.raises(IsADirectoryError) as info:
        check_writable(target.parent)
    assert info.value.filename == str(target.parent)


def test_a_manifest_matches_only_the_same_inputs_and_unchanged_outputs(tmp_path):
    a, b = atomic_write_text(tmp_path / "a.csv", "1,2\n"), atomic_write_text(tmp_path / "b.json", "{}\n")
    inputs = {"version": "1.0", "options": {"quick": False}}
    manifest = write_manifest(tmp_path / "manifest.json", inputs, [a, b])
    doc = json.loads(manifest.read_text())
    assert doc["outputs"] == {"a.csv": file_digest(a), "b.json": file_digest(b)}
    assert manifest_matches(manifest, {"options": {"quick": False}, "version": "1.0"})  # key order aside
    assert not manifest_matches(manifest, {"version": "1.1", "options": {"quick": False}})
    assert not manifest_matches(manifest, {"version": "1.0", "options": {"quick": True}})
    b.write_text("{")  # truncated after the manifest was written
    assert not manifest_matches(manifest, inputs)
    b.write_text("{}\n")
    assert manifest_matches(manifest, inputs)
    a.unlink()
    assert not manifest_matches(manifest, inputs)
    manifest.write_text(manifest.read_text()[:20])
    assert not manifest_matches(manifest, inputs)
    assert not manifest_matches(tmp_path / "missing.json", inputs)
