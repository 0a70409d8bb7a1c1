"""Files in run and sweep folders: the user's umask, no writing through links, locks that never
truncate, markers that must be whole to count, and numbers that mean one thing."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys

import numpy as np
import pytest

from morphbench import validate
from morphbench.errors import MorphbenchError
from morphbench.files import (lock_exclusively, open_no_follow, remove_stale_temporaries, save_npz_atomically,
                              temporary_pattern, write_atomically, write_text_atomically)
from morphbench.sweep.worker import is_done, read_marker


def test_atomic_writes_take_the_users_umask(tmp_path):
    old = os.umask(0o022)
    try:
        write_text_atomically(tmp_path / "a.txt", "x")
        os.umask(0o077)
        write_text_atomically(tmp_path / "b.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o644  # colleagues can read reports
    assert stat.S_IMODE((tmp_path / "b.txt").stat().st_mode) == 0o600


def test_a_lock_neither_truncates_nor_follows_a_link(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("data")
    (tmp_path / "lock").symlink_to(victim)
    with pytest.raises(MorphbenchError, match="symbolic link"):
        lock_exclusively(tmp_path / "lock", "busy")
    with pytest.raises(MorphbenchError, match="symbolic link"):
        open_no_follow(tmp_path / "lock", "a")
    assert victim.read_text() == "data"
    (tmp_path / "real").write_text("kept")
    handle = lock_exclusively(tmp_path / "real", "busy")
    with pytest.raises(MorphbenchError, match="busy"):
        lock_exclusively(tmp_path / "real", "busy")
    handle.close()
    assert (tmp_path / "real").read_text() == "kept"


@pytest.mark.parametrize("content", ["", "{", "[]", "null", '{"state": "failed"}', "\x00\xff"])
def test_a_damaged_done_marker_does_not_count_as_done(tmp_path, content):
    (tmp_path / "DONE").write_text(content, errors="surrogateescape")
    assert not is_done(tmp_path)
    assert "state" not in read_marker(tmp_path / "DONE") or read_marker(tmp_path / "DONE")["state"] != "done"
    (tmp_path / "DONE").write_text(json.dumps({"state": "done"}))
    assert is_done(tmp_path)


@pytest.mark.parametrize("text, value", [("-0", 0.0), ("0.15", 0.15), ("+1e-2", 0.01), (" 2 ", 2.0)])
def test_numbers_read_one_way(text, value):
    parsed = validate.number(text, "x")
    assert parsed == value and str(parsed) == str(value)  # "-0" is the body "0", not "-0"


@pytest.mark.parametrize("text", ["٣", "1_000", "0x10", "1e400", "nan", "", "1,5", "½"])
def test_numbers_that_python_would_read_otherwise_are_refused(text):
    with pytest.raises(MorphbenchError):
        validate.number(text, "x")


def test_minus_zero_stroke_names_plain_spot(tmp_path, capsys):
    from morphbench.cli import main

    assert main(["model", "--stroke", "-0", "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spot_stroke_0mm.urdf", "spot_stroke_0mm.xml"]


def test_status_csv_carries_a_heartbeat(tmp_path):
    """A killed sweep cannot rewrite its status.csv; the time of the last write tells the reader."""
    import datetime

    import pandas as pd

    from morphbench.sweep.runner import STATUS_REFRESH_S, write_status

    write_status(tmp_path, [{"run": "0-s0", "stroke_m": 0.0, "seed": 0, "state": "running", "iterations_done": 3,
                             "iterations": 6, "wall_s": "", "error": ""}])
    row = pd.read_csv(tmp_path / "status.csv").iloc[0]
    age = datetime.datetime.now(datetime.timezone.utc) - datetime.datetime.fromisoformat(row["updated_utc"])
    assert row["state"] == "running" and datetime.timedelta(0) <= age < datetime.timedelta(seconds=STATUS_REFRESH_S)


def test_a_file_is_written_under_exactly_the_name_given(tmp_path):
    # NumPy appends .npz to a path that does not end in it (x.NPZ); a file handle is taken as it is.
    save_npz_atomically(tmp_path / "x.NPZ", {"a": np.arange(3)})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.NPZ"]
    with np.load(tmp_path / "x.NPZ") as data:
        np.testing.assert_array_equal(data["a"], np.arange(3))
    # A legal name of 254 bytes (the limit is 255): the temporary's name must stay legal too.
    long = "r" * 250 + ".csv"
    write_text_atomically(tmp_path / long, "x")
    long_no_suffix = "n" * 254
    write_text_atomically(tmp_path / long_no_suffix, "y")
    assert (tmp_path / long).read_text() == "x" and (tmp_path / long_no_suffix).read_text() == "y"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["x.NPZ", long, long_no_suffix])


def test_a_killed_writers_temporaries_are_found_and_removed_and_nothing_else(tmp_path):
    def interrupted(tmp):
        tmp.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomically(tmp_path / "latest.npz", interrupted)
    assert not list(tmp_path.iterdir())  # an interrupted write cleans up after itself ...
    # ... but a SIGKILL cannot: what it leaves matches the pattern and only that is removed.
    for name in (".latest.abc123.npz", ".latest.zz.npz", ".best.q1.npz", "latest.npz", ".latestx.npz", "notes.txt"):
        (tmp_path / name).write_text("x")
    assert tmp_path.glob(temporary_pattern(tmp_path / "latest.npz"))
    remove_stale_temporaries(tmp_path, ["latest.npz", "best.npz"])
    assert sorted(p.name for p in tmp_path.iterdir()) == [".latestx.npz", "latest.npz", "notes.txt"]


def test_a_model_is_written_whole_or_not_at_all(tmp_path, monkeypatch):
    # A full disk while the MJCF is written (the URDF already done): neither file appears, no temporary stays.
    import errno

    from morphbench import files
    from morphbench.model import write_model
    from morphbench.morphology import Morphology

    real_fdopen, calls = os.fdopen, []

    class FullDisk:
        def __init__(self, handle):
            self.handle = handle

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.handle.close()

        def write(self, text):
            raise OSError(errno.ENOSPC, "No space left on device")

    def fdopen(fd, *args, **kwargs):
        calls.append(fd)
        handle = real_fdopen(fd, *args, **kwargs)
        return FullDisk(handle) if len(calls) == 2 else handle

    monkeypatch.setattr(files.os, "fdopen", fdopen)
    with pytest.raises(MorphbenchError, match="No space left on device"):
        write_model(Morphology(0.15), tmp_path / "m")
    assert len(calls) == 2 and list((tmp_path / "m").iterdir()) == []
    monkeypatch.setattr(files.os, "fdopen", real_fdopen)
    urdf, xml, _ = write_model(Morphology(0.15), tmp_path / "m")
    assert sorted(p.name for p in (tmp_path / "m").iterdir()) == sorted([urdf.name, xml.name])


@pytest.fixture
def small_disk(tmp_path):
    """A real 24 kB file system (tmpfs): full disks as the kernel makes them, not a mocked write.
    Mounting needs root; where the machine does not allow it the tests that use it are skipped."""
    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=24k", "tmpfs", str(disk)], capture_output=True).returncode:
        pytest.skip("this machine does not let the tests mount a tmpfs")
    yield disk
    subprocess.run(["umount", "-l", str(disk)], capture_output=True)


def _morphbench_on(cwd, *args):
    return subprocess.run([sys.executable, "-m", "morphbench", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def test_a_really_full_disk_leaves_whole_files_or_none(small_disk):
    # The model's URDF (16.5 kB) fits in 24 kB, its MJCF (12.7 kB) does not: neither may appear.
    result = _morphbench_on(small_disk, "model", "--stroke", "0.15", "--out", "m")
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert "No space left on device" in result.stderr
    assert [p.name for p in small_disk.rglob("*") if p.is_file()] == []
    # A terrain tile (25.6 kB of heights) on the same disk: no file under the name, no hidden temporary.
    result = _morphbench_on(small_disk, "terrain", "flat", "--eval", "--save", "x.npz")
    assert result.returncode == 2 and "No space left on device" in result.stderr, result.stderr
    assert [p.name for p in small_disk.rglob("*") if p.is_file()] == []
    # With room, the same commands write whole files (the disk was the only fault).
    subprocess.run(["mount", "-o", "remount,size=128k", str(small_disk)], check=True)
    assert _morphbench_on(small_disk, "model", "--stroke", "0.15", "--out", "m").returncode == 0
    assert _morphbench_on(small_disk, "terrain", "flat", "--eval", "--save", "x.npz").returncode == 0
    assert sorted(p.name for p in small_disk.rglob("*") if p.is_file()) == sorted(
        ["spot_stroke_150mm.urdf", "spot_stroke_150mm.xml", "x.npz"])
    with np.load(small_disk / "x.npz") as saved:
        assert saved["heights"].shape == (80, 80)


def test_a_json_record_is_an_object_or_one_sentence_naming_the_file_and_the_remedy(tmp_path):
    from morphbench.files import read_json_object

    good = tmp_path / "good.json"
    good.write_text('{"duration_s": 20.0}')
    assert read_json_object(good, "evaluate again") == {"duration_s": 20.0}
    for name, text, detail in (("cut.json", '{"duration', "JSONDecodeError"), ("list.json", "[20.0]", "not a JSON object"),
                               ("bytes.json", b"\xff\xfe{", "UnicodeDecodeError")):
        path = tmp_path / name
        path.write_bytes(text) if isinstance(text, bytes) else path.write_text(text)
        with pytest.raises(MorphbenchError, match=rf"'{path}' is damaged \({detail}.*\); evaluate again\.$"):
            read_json_object(path, "evaluate again")
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)  # would block a plain read forever
    with pytest.raises(MorphbenchError, match="is not a regular file"):
        read_json_object(fifo, "evaluate again")
    with pytest.raises(FileNotFoundError):
        read_json_object(tmp_path / "absent.json", "evaluate again")
