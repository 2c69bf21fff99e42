"""foamcases.foamio on real meshes, ascii, binary and decomposed, against independent readers
and OpenFOAM's own numbers."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from analysis import facelayers
from analysis.readers import MissingData
from foamcases import __main__ as cli
from foamcases import foamio
from foamcases.dictionaries import write_case
from foamcases.runner import build_mesh, foam_env
from foamcases.spec import CaseSpec

from . import ofreference as ofr

pytestmark = pytest.mark.openfoam
NP = 2


def _run(case: Path, *cmd: str) -> None:
    with (case / f"log.{cmd[0]}").open("w") as fh:
        assert subprocess.call(list(cmd), cwd=case, stdout=fh, stderr=subprocess.STDOUT,
                               env=foam_env()) == 0, cmd


@pytest.fixture(scope="module", params=["tiny", "res1"])
def cases(request, tmp_path_factory) -> tuple[Path, Path]:
    """The same mesh written ascii and binary, each decomposed on NP ranks, with the cell
    centres C written at 0. tiny: blockMesh's hexahedra; res1: refineMesh's split cells, whose
    faces next to the split ones have five and six points."""
    spec = CaseSpec(mesh=request.param, model="OEM", np=NP, T_1=0.02, T_2=0.06,
                    write_interval_T=0.03)
    root = tmp_path_factory.mktemp("foamio")
    case = write_case(spec, root / request.param)
    build_mesh(case, spec, lambda s: None)
    _run(case, "checkMesh")
    _run(case, "postProcess", "-func", "writeCellCentres", "-time", "0")
    binary = root / f"{request.param}_binary"
    shutil.copytree(case, binary, symlinks=True)
    control = binary / "system/controlDict"
    text, n = re.subn(r"(writeFormat\s+)ascii;", r"\1binary;", control.read_text())
    assert n == 1
    control.write_text(text)
    _run(binary, "foamFormatConvert", "-constant")
    for c in (case, binary):
        _run(c, "decomposePar", "-force")
    assert foamio.read_header(binary / "constant/polyMesh/faces")["format"] == "binary"
    assert foamio.read_header(binary / "processor1/constant/polyMesh/points")["format"] == \
        "binary"
    assert foamio.read_header(binary / "0/C")["format"] == "binary"
    return case, binary


def test_mesh_equals_the_tests_own_reader(cases):
    case, _ = cases
    mesh = foamio.read_mesh(foamio.mesh_dir(case))
    ref = ofr.read_mesh(case)
    assert mesh.points.dtype == np.float64 and mesh.owner.dtype == np.int64
    assert np.array_equal(mesh.points, ref.points)
    assert np.array_equal(mesh.owner, ref.owner) and np.array_equal(mesh.neighbour, ref.neighbour)
    assert len(mesh.faces) == len(ref.faces)
    assert all(np.array_equal(a, b) for a, b in zip(mesh.faces, ref.faces, strict=True))
    assert [(p.name, p.type, p.start, p.size) for p in mesh.patches.values()] == \
        [(p.name, p.type, p.start, p.size) for p in ref.patches]
    assert mesh.n_cells == ref.n_cells == foamio.cell_count(foamio.mesh_dir(case)) == \
        cli._mesh_cells(case)
    if case.name == "res1":
        assert max(f.size for f in mesh.faces) > 4  # the polygons foamlib is slow on
    geo = foamio.face_geometry(mesh.points, mesh.faces)
    np.testing.assert_allclose(geo.centre, ref.Cf, rtol=0, atol=1e-12)
    np.testing.assert_allclose(geo.area, ref.Sf, rtol=0, atol=1e-12)
    inlet = mesh.patches["inlet"]
    assert np.array_equal(foamio.patch_face_centres(case, "inlet"),
                          geo.centre[inlet.start:inlet.start + inlet.size])


def test_boundary_faces_enclose_checkmeshs_total_volume(cases):
    # Gauss: V = (1/3) sum over the boundary of x_f . S_f, exact for the primitiveMesh face
    # centres and areas whose pyramids checkMesh sums (the fan's area vectors close each cell).
    case, _ = cases
    total = float(re.search(r"Total volume = ([0-9.eE+-]+?)\.\s",
                            (case / "log.checkMesh").read_text()).group(1))
    mesh = foamio.read_mesh(foamio.mesh_dir(case))
    geo = foamio.face_geometry(mesh.points, mesh.faces)
    ni = mesh.n_internal
    volume = np.einsum("ij,ij->", geo.centre[ni:], geo.area[ni:]) / 3.0
    assert volume == pytest.approx(total, rel=1e-10)
    # and each cell is closed: its faces' outward area vectors sum to zero
    closure = np.zeros((mesh.n_cells, 3))
    np.add.at(closure, mesh.owner, geo.area)
    np.add.at(closure, mesh.neighbour, -geo.area[:ni])
    assert np.abs(closure).max() < 1e-12


def test_binary_mesh_and_fields_equal_the_ascii_ones(cases):
    case, binary = cases
    a, b = (foamio.read_mesh(foamio.mesh_dir(c)) for c in cases)
    assert np.array_equal(a.points, b.points) and b.points.dtype == np.float64
    assert np.array_equal(a.owner, b.owner) and b.owner.dtype == np.int64
    assert np.array_equal(a.neighbour, b.neighbour) and a.patches == b.patches
    assert all(np.array_equal(x, y) for x, y in zip(a.faces, b.faces, strict=True))
    assert foamio.cell_count(foamio.mesh_dir(binary)) == a.n_cells
    la, lb = facelayers.read_polymesh(case), facelayers.read_polymesh(binary)
    for name in ("points", "face_centres", "face_areas", "owner", "neighbour", "cell_centres"):
        assert np.array_equal(getattr(la, name), getattr(lb, name)), name
    n = a.n_cells
    for name, shape in (("C", (n, 3)), ("Cz", (n,)), ("U", (n, 3)), ("p", (n,))):
        fa = facelayers.read_internal_field(case / "0" / name, n)
        fb = facelayers.read_internal_field(binary / "0" / name, n)
        assert fa.shape == fb.shape == shape
        # ascii holds writePrecision digits, binary all of them
        np.testing.assert_allclose(fa, fb, rtol=1e-10, atol=1e-12)


def test_decomposed_ranks_map_onto_the_whole_mesh(cases):
    whole_ascii = foamio.read_mesh(foamio.mesh_dir(cases[0]))
    whole = foamio.face_geometry(whole_ascii.points, whole_ascii.faces)
    for case in cases:
        cells = []
        for k in range(NP):
            d = foamio.mesh_dir(case, k)
            mesh = foamio.read_mesh(d)
            assert foamio.cell_count(d) == mesh.n_cells
            point_of = foamio.read_labels(d / "pointProcAddressing")
            face_of = foamio.read_labels(d / "faceProcAddressing")  # +-(face + 1): - flipped
            cells.append(foamio.read_labels(d / "cellProcAddressing"))
            assert cells[-1].size == mesh.n_cells
            assert np.array_equal(mesh.points, whole_ascii.points[point_of])
            geo = foamio.face_geometry(mesh.points, mesh.faces)
            g = np.abs(face_of) - 1
            np.testing.assert_allclose(geo.centre, whole.centre[g], rtol=0, atol=1e-12)
            np.testing.assert_allclose(geo.area, np.sign(face_of)[:, None] * whole.area[g],
                                       rtol=0, atol=1e-12)
            procs = [p for p in mesh.patches.values() if p.type == "processor"]
            assert [p.name for p in procs] == [f"procBoundary{k}to{1 - k}"]
            assert procs[0].start + procs[0].size == len(mesh.faces)
        assert np.array_equal(np.sort(np.concatenate(cells)), np.arange(whole_ascii.n_cells))


def test_damaged_files_are_errors_naming_them(cases, tmp_path):
    case, _ = cases
    pm = tmp_path / "constant/polyMesh"
    shutil.copytree(foamio.mesh_dir(case), pm)
    n = foamio.read_mesh(pm).n_cells
    for name in ("faces", "points", "owner"):
        good = (foamio.mesh_dir(case) / name).read_bytes()
        (pm / name).write_bytes(good[: len(good) // 2])
        with pytest.raises(foamio.FoamReadError, match=re.escape(str(pm / name))):
            foamio.read_mesh(pm)
        with pytest.raises(MissingData, match=re.escape(str(pm / name))):
            facelayers.read_polymesh(tmp_path)
        (pm / name).write_bytes(good)
    (pm / "neighbour").unlink()
    with pytest.raises(MissingData, match="neighbour missing"):
        facelayers.read_polymesh(tmp_path)
    good = (case / "0/C").read_bytes()
    cut = tmp_path / "C"
    cut.write_bytes(good[: len(good) // 2])
    with pytest.raises(foamio.FoamReadError, match=re.escape(str(cut))):
        foamio.read_internal_field(cut, n)
    assert foamio.cell_count(tmp_path / "nowhere") is None
