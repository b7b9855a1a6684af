"""The import contract (pyproject.toml, [tool.importlinter]) holds, and it is a real check: a core
module that imports an adapter breaks it."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT = shutil.which("lint-imports") or str(Path(sys.executable).parent / "lint-imports")


def _lint(cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([LINT, "--no-cache"], cwd=cwd, capture_output=True, text=True, timeout=300)


@pytest.mark.skipif(not Path(LINT).exists(), reason="import-linter not installed (pip install -e '.[test]')")
def test_import_contracts_hold():
    res = _lint(ROOT)
    assert res.returncode == 0, res.stdout[-3000:]
    assert "0 broken" in res.stdout


@pytest.mark.skipif(not Path(LINT).exists(), reason="import-linter not installed (pip install -e '.[test]')")
def test_a_core_import_of_an_adapter_breaks_the_contract(tmp_path):
    for pkg in ("film_pip", "perception", "mapping", "adapters"):
        shutil.copytree(ROOT / pkg, tmp_path / pkg, ignore=shutil.ignore_patterns("checkpoints", "__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    (tmp_path / "film_pip" / "leak.py").write_text("from adapters.kuka.world import KukaWorld\n")
    res = subprocess.run([LINT, "--no-cache"], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                         env={"PYTHONPATH": str(tmp_path), "PATH": str(Path(sys.executable).parent)})
    assert res.returncode != 0
    assert "the core never imports adapters, mapping or perception BROKEN" in res.stdout
