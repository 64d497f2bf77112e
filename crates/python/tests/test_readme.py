"""The README's "From Python" example, extracted from README.md and run as it stands (in a
temporary directory, from the repository root's paths), so the documentation cannot rot."""

import os
import re
import runpy

from conftest import REPO


def from_python_example():
    text = (REPO / "README.md").read_text()
    section = text.split("\n## From Python\n", 1)
    assert len(section) == 2, 'README.md has no "## From Python" section'
    blocks = re.findall(r"```python\n(.*?)```", section[1].split("\n## ", 1)[0], re.S)
    assert blocks, 'the "From Python" section has no python code block'
    return blocks[0]


def test_readme_example_runs(tmp_path, monkeypatch):
    # run where a reader would: a directory with robots/ in it (the repository's, linked)
    (tmp_path / "robots").symlink_to(REPO / "robots")
    script = tmp_path / "readme_example.py"
    script.write_text(from_python_example())
    monkeypatch.chdir(tmp_path)
    namespace = runpy.run_path(str(script))
    saved = namespace["model"]
    assert os.path.exists("ur5e-python.json")
    assert open("ur5e-python.json").read() == saved.to_json()
