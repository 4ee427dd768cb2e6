import json
import os

import pytest

from ltlsyn.exceptions import OutputError
from ltlsyn.io.output import MANIFEST, OutputDir


def test_writes_files_and_manifest(tmp_path):
    out = OutputDir(tmp_path / "new" / "dir")
    out.write_text("report.json", '{"a": 1}')
    out.write_bytes("fig.png", b"\x89PNG")
    assert json.loads((tmp_path / "new/dir/report.json").read_text()) == {"a": 1}
    assert json.loads((tmp_path / "new/dir" / MANIFEST).read_text())["files"] == [
        "fig.png",
        "report.json",
    ]
    # no temporary files remain
    assert sorted(p.name for p in (tmp_path / "new/dir").iterdir()) == [
        MANIFEST,
        "fig.png",
        "report.json",
    ]


def test_rerun_overwrites_own_files(tmp_path):
    OutputDir(tmp_path).write_text("report.json", "old")
    out = OutputDir(tmp_path)
    out.write_text("report.json", "new")
    assert (tmp_path / "report.json").read_text() == "new"


def test_refuses_directory_with_foreign_files(tmp_path):
    (tmp_path / "thesis.tex").write_text("precious")
    with pytest.raises(OutputError) as info:
        OutputDir(tmp_path)
    assert "thesis.tex" in str(info.value) and "--force" in str(info.value)


def test_force_writes_beside_foreign_files_and_deletes_nothing(tmp_path):
    (tmp_path / "thesis.tex").write_text("precious")
    out = OutputDir(tmp_path, force=True)
    out.write_text("report.json", "{}")
    assert (tmp_path / "thesis.tex").read_text() == "precious"
    with pytest.raises(OutputError, match="not written by ltlsyn"):
        out.write_text("thesis.tex", "overwrite attempt")
    assert (tmp_path / "thesis.tex").read_text() == "precious"


def test_failed_write_leaves_previous_version(tmp_path):
    out = OutputDir(tmp_path)
    out.write_text("plan.json", "v1")

    def boom(path):
        path.write_text("half")
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError):
        out.write_with("plan.json", boom)
    assert (tmp_path / "plan.json").read_text() == "v1"
    assert not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]


def test_out_path_that_is_a_file(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(OutputError, match="is a file"):
        OutputDir(f)


@pytest.mark.parametrize("name", ["../escape.json", "a/b.json", "", MANIFEST])
def test_bad_names(tmp_path, name):
    with pytest.raises(OutputError):
        OutputDir(tmp_path).write_text(name, "x")


def test_corrupt_manifest(tmp_path):
    (tmp_path / MANIFEST).write_text("not json")
    with pytest.raises(OutputError, match="unreadable"):
        OutputDir(tmp_path)
