"""The tree stays clean under the ruff rules of pyproject.toml ([tool.ruff])."""
from pathlib import Path
import subprocess
import sys

import pytest

pytestmark = pytest.mark.unit

ROOT = Path(__file__).resolve().parents[1]


def test_the_tree_is_clean_under_ruff():
    """``ruff check`` over the whole repository (ruff is in the ``test`` extra) finds nothing."""
    proc = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", str(ROOT)], cwd=ROOT,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
