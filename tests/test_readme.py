"""README.md is a promise: its scripting example runs, and its test command is the one CI runs."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_the_scripting_example_runs(tmp_path):
    example = re.search(r"## Scripting\s+```python\n(.*?)```", README, re.S).group(1)
    run = subprocess.run(
        [sys.executable, "-c", example], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "wave.stick").is_file()


def test_ci_runs_the_readme_test_command():
    block = re.search(
        r"<!-- test-command -->\s*```bash\n(.*?)```\s*<!-- /test-command -->", README, re.S
    )
    assert block and "pytest" in block.group(1)
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "<!-- test-command -->" in ci  # .ci/run extracts the command from between the markers
