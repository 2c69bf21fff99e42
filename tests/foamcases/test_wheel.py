"""A wheel of the project writes and meshes a case without the checkout: the dictionaries
and scripts are package data (foamcases/templates)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from foamcases.caserecord import CaseRecord
from foamcases.foamenv import foam_env

ROOT = Path(__file__).resolve().parents[2]
# What the wheel is built from (pyproject.toml's packages and readme), copied so the build
# writes its build/ and egg-info into the temporary copy, never into the checkout.
SOURCES = ("pyproject.toml", "README.md", "foamcases", "analysis", "hrsph_ref", "outdirs")


def _run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None) -> str:
    res = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=300,
                         stdin=subprocess.DEVNULL, check=False)
    assert res.returncode == 0, f"{cmd} failed:\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
    return res.stdout


@pytest.mark.openfoam
def test_a_wheel_install_writes_and_meshes_a_case(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, src / name,
                            ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(ROOT / name, src / name)
    dist = tmp_path / "dist"
    # Build isolation, as `pip install .` does: the venv's own setuptools (ensurepip's) is
    # older than pyproject.toml's build requirement (the SPDX license needs setuptools 77).
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(dist), "."],
         cwd=src)
    (wheel,) = dist.glob("engine_les-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        assert "foamcases/templates/system/blockMeshDict" in zf.namelist()

    # A fresh venv without pip: this interpreter's pip installs into it, and the dependencies
    # come from this interpreter's site-packages through a .pth line (.venv is no system
    # site, so --system-site-packages would not reach them). The line is read after the venv's
    # own site-packages, so the wheel's foamcases is the one imported; .venv's editable
    # finder is not (.pth files of an added directory are not processed).
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], cwd=tmp_path)
    py = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", str(py), "install", "--quiet", "--no-deps",
          "--no-index", str(wheel)], cwd=tmp_path)
    site = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                     cwd=tmp_path).strip())
    (site / "deps.pth").write_text(sysconfig.get_path("purelib") + "\n")

    work = tmp_path / "work"
    work.mkdir()
    env = foam_env()
    env.pop("PYTHONPATH", None)
    where = _run([str(py), "-c", "import foamcases.dictionaries as d; print(d.TEMPLATES)"],
                 cwd=work, env=env).strip()
    assert Path(where) == site / "foamcases" / "templates"

    case = work / "case"
    _run([str(py), "-m", "foamcases", "new", str(case), "--mesh", "tiny"], cwd=work, env=env)
    cells = CaseRecord.read(case).derived.cells
    _run(["blockMesh", "-case", str(case)], cwd=work, env=env)
    out = _run(["checkMesh", "-case", str(case)], cwd=work, env=env)
    assert "Mesh OK." in out
    assert int(re.search(r"^\s*cells:\s+(\d+)", out, re.M).group(1)) == cells
    assert os.access(case / "Allrun", os.X_OK)
