"""The README's "From Python" example, extracted from README.md and run as it stands (in a
temporary directory holding robots/), so the documentation cannot rot: it must run, save the
model file and print exactly the output the README shows."""

import re
import subprocess
import sys

from conftest import REPO


def from_python_section():
    text = (REPO / "README.md").read_text()
    section = text.split("\n## From Python\n", 1)
    assert len(section) == 2, 'README.md has no "## From Python" section'
    body = section[1].split("\n## ", 1)[0]
    code = re.findall(r"```python\n(.*?)```", body, re.S)
    shown = re.findall(r"prints\n\n```text\n(.*?)```", body, re.S)
    assert code and shown, 'the "From Python" section needs a python block and its output'
    return code[0], shown[0]


def test_readme_example_runs_and_prints_what_the_readme_shows(tmp_path):
    code, shown = from_python_section()
    (tmp_path / "robots").symlink_to(REPO / "robots")
    script = tmp_path / "readme_example.py"
    script.write_text(code)
    done = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout == shown
    assert (tmp_path / "ur5e-python.json").read_text().startswith("{")
