"""foamcases.foamio on real meshes: the same arrays as the hand-written readers it replaces."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from analysis import facelayers
from foamcases import __main__ as cli
from foamcases import foamio, polymesh
from foamcases.dictionaries import write_case
from foamcases.runner import build_mesh, foam_env
from foamcases.spec import CaseSpec

pytestmark = pytest.mark.openfoam


def _run(case: Path, *cmd: str) -> None:
    with (case / f"log.{cmd[0]}").open("w") as fh:
        assert subprocess.call(list(cmd), cwd=case, stdout=fh, stderr=subprocess.STDOUT,
                               env=foam_env()) == 0, cmd


@pytest.fixture(scope="module", params=["tiny", "res1"])
def meshed(request, tmp_path_factory) -> Path:
    # tiny: blockMesh's hexahedra and prisms; res1: refineMesh's split cells and faces
    spec = CaseSpec(mesh=request.param, model="OEM", T_1=0.02, T_2=0.06, write_interval_T=0.03)
    case = write_case(spec, tmp_path_factory.mktemp("foamio") / request.param)
    build_mesh(case, spec, lambda s: None)
    _run(case, "postProcess", "-func", "writeCellCentres", "-time", "0")
    return case


def test_mesh_arrays_equal_the_hand_written_readers(meshed):
    old = facelayers.read_polymesh(meshed)
    raw = foamio.read_mesh(foamio.mesh_dir(meshed))
    geo = foamio.face_geometry(raw.points, raw.faces)
    ni = raw.n_internal
    cc = foamio.cell_centres(raw.owner, raw.neighbour, geo.mean, geo.area, raw.n_cells)
    assert np.array_equal(raw.points, old.points) and raw.points.dtype == old.points.dtype
    assert np.array_equal(raw.owner[:ni], old.owner) and raw.owner.dtype == old.owner.dtype
    assert np.array_equal(raw.neighbour, old.neighbour)
    assert np.array_equal(geo.mean[:ni], old.face_centres)
    assert np.array_equal(geo.area[:ni], old.face_areas)
    assert np.array_equal(cc, old.cell_centres)

    pm = foamio.mesh_dir(meshed)
    assert len(raw.faces) == len(polymesh.read_faces(pm))
    assert all(np.array_equal(a, b) for a, b in zip(raw.faces, polymesh.read_faces(pm),
                                                    strict=True))
    assert {n: (p.start, p.size) for n, p in raw.patches.items()} == polymesh.read_patches(pm)
    for patch in raw.patches:
        assert np.array_equal(foamio.patch_face_centres(meshed, patch),
                              polymesh.patch_face_centres(meshed, patch))


def test_fields_and_cell_count_equal_the_hand_written_readers(meshed):
    n = foamio.read_mesh(foamio.mesh_dir(meshed)).n_cells
    for name in ("C", "Cx", "U", "p"):
        new = foamio.read_internal_field(meshed / "0" / name, n)
        old = facelayers.read_internal_field(meshed / "0" / name, n)
        assert new.shape == old.shape and new.dtype == old.dtype
        assert np.array_equal(new, old)
    assert foamio.cell_count(foamio.mesh_dir(meshed)) == cli._mesh_cells(meshed) == n
