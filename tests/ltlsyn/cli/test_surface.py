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


def test_a_reader_that_closes_the_pipe_ends_the_command_quietly():
    """``ltlsyn check MODEL | head -0``: no "internal error", the SIGPIPE status."""
    import subprocess
    import sys

    from ltlsyn.cli.main import EXIT_BROKEN_PIPE

    command = [sys.executable, "-m", "ltlsyn", "check", "models/paper_example2.toml"]
    with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE) as proc:
        assert proc.stdout is not None and proc.stderr is not None
        proc.stdout.close()  # the reader is gone before the command writes (it imports first)
        err = proc.stderr.read().decode()
        code = proc.wait(timeout=120)
    assert code == EXIT_BROKEN_PIPE and "error" not in err, err
