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


# ------------------------------------------------------------------ reading inputs


def test_an_input_is_checked_for_path_size_and_encoding_before_it_is_parsed(tmp_path):
    from inertial_dr.core.errors import ConfigurationError, ResultFileNotFoundError
    from inertial_dr.core.inputs import input_path, read_input_text

    good = tmp_path / "t.csv"
    good.write_text("a,b\n1,2\n")
    assert read_input_text(good, "table") == "a,b\n1,2\n"
    with pytest.raises(ConfigurationError, match=r"^table: expected a file path, got ''$"):
        input_path("", "table")
    with pytest.raises(ConfigurationError, match=r"^table: not a usable file path: 'a\\x00b'$"):
        input_path("a\x00b", "table")
    with pytest.raises(ResultFileNotFoundError, match=rf"^no table at {tmp_path / 'none.csv'}$"):
        input_path(tmp_path / "none.csv", "table")
    with pytest.raises(ConfigurationError, match=rf"^table {tmp_path} is not a regular file$"):
        input_path(tmp_path, "table")
    with pytest.raises(ConfigurationError, match=r"^cannot read table .*: File name too long$"):
        input_path(tmp_path / ("x" * 5000), "table")
    with pytest.raises(ConfigurationError, match=rf"^table {good} is larger than 4 bytes, the most a table may be$"):
        read_input_text(good, "table", max_bytes=4)
    bad = tmp_path / "bad.csv"
    bad.write_bytes(b"a,b\n1,\xff\n")
    with pytest.raises(ConfigurationError, match=rf"^table {bad} is not UTF-8 text: byte 0xff at offset 6$"):
        read_input_text(bad, "table")


def test_npz_headers_give_shapes_without_inflating_and_refuse_pickles_and_bombs(tmp_path):
    import numpy as np

    from inertial_dr.core.errors import ConfigurationError
    from inertial_dr.core.inputs import npz_headers

    path = tmp_path / "a.npz"
    np.savez_compressed(path, t=np.zeros(1000), meta=np.array("{}"))
    headers = npz_headers(path, "run")
    assert headers["t"] == ((1000,), np.dtype(float)) and headers["meta"][0] == ()
    with pytest.raises(ConfigurationError, match=r"its arrays would take 7.82 KiB in memory, more than the 4 KiB"):
        npz_headers(path, "run", max_bytes=4096)
    np.savez(tmp_path / "objects.npz", x=np.array([{}], dtype=object))
    with pytest.raises(ConfigurationError, match="array 'x' holds Python objects, which are not loaded"):
        npz_headers(tmp_path / "objects.npz", "run")
    (tmp_path / "text.npz").write_text("no archive")
    with pytest.raises(ConfigurationError, match="is not a readable .npz archive: File is not a zip file"):
        npz_headers(tmp_path / "text.npz", "run")
