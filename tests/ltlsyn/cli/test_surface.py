"""Small things a user expects of the command line: --version, a default --out, readable files."""

import os
import stat
from importlib.metadata import version

import pytest

from ltlsyn.cli import main


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        from ltlsyn.cli.main import build_parser

        build_parser().parse_args(["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"ltlsyn {version('ltlsyn')}"
    assert main(["--version"]) == 0


def test_solve_writes_to_out_model_by_default_with_readable_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    model = os.path.join(
        os.path.dirname(__file__), "..", "..", "..", "models", "paper_example1.toml"
    )
    old = os.umask(0o022)
    try:
        assert main(["solve", model, "--no-baseline", "--no-figures", "--quiet"]) == 0
    finally:
        os.umask(old)
    out = tmp_path / "out" / "paper_example1"
    report = out / "report.json"
    assert report.exists()
    assert stat.S_IMODE(report.stat().st_mode) == 0o644
