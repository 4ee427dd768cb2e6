"""The README tells the truth: its Python example runs as written, its test command is CI's."""

import contextlib
import io
import os
import re

from tests.paths import REPO

README = (REPO / "README.md").read_text()


def test_the_python_example_runs_as_written():
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert len(blocks) == 1
    out = io.StringIO()
    cwd = os.getcwd()
    os.chdir(REPO)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(blocks[0], "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    status, events, tube = out.getvalue().split()
    assert status == "satisfied" and int(events) == 9 and float(tube) <= 0.05


def test_the_test_command_is_what_ci_runs():
    command = re.findall(r"```bash\n# run the whole test suite[^\n]*\n([^\n]+)\n```", README)
    ci = (REPO / ".ci" / "run").read_text()
    assert len(command) == 1 and command[0] in ci.splitlines()
