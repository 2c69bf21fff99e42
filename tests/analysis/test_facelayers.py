"""Face layers on a real blockMesh mesh: areas, interpolation and fluxes against exact values."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
import pyvista as pv

from analysis import facelayers, measures
from analysis.readers import MissingData
from foamcases.dictionaries import write_case
from foamcases.runner import foam_env
from foamcases.spec import PLANES_Z_OVER_R, CaseSpec

pytestmark = pytest.mark.openfoam


@pytest.fixture(scope="module")
def mesh_case(tmp_path_factory):
    case = write_case(CaseSpec(mesh="tiny", model="OEM", T_1=0.02, T_2=0.06, write_interval_T=0.03),
                      tmp_path_factory.mktemp("fl") / "c")
    with (case / "log.blockMesh").open("w") as fh:
        assert subprocess.call(["blockMesh"], cwd=case, stdout=fh, stderr=subprocess.STDOUT,
                               env=foam_env()) == 0
    return case, facelayers.read_polymesh(case)


def _cell_centres(case):
    # pyvista's reader, independent of facelayers' own centres
    reader = pv.POpenFOAMReader(str(case / "case.foam"))
    reader.disable_all_patch_arrays()
    reader.enable_patch_array("internalMesh")
    out = reader.read()
    internal = out["internalMesh"] if "internalMesh" in out.keys() else out[0]
    return np.asarray(internal.cell_centers().points)


def test_layers_cover_the_cylinder_section(mesh_case):
    case, mesh = mesh_case
    for zr in PLANES_Z_OVER_R[1:]:
        lay = facelayers.face_layer(mesh, zr)
        p = facelayers.layer_plane(mesh, lay, {})
        # the O-grid's straight edges inscribe the circle: its area is just below pi R^2
        assert 0.99 * np.pi < p.area.sum() <= np.pi
        assert np.hypot(p.xyz[:, 0], p.xyz[:, 1]).max() < 1.0
        assert abs(lay.z - zr) < 0.2  # the nearest layer, within a tiny cell's height
        assert np.all((lay.weight > 0) & (lay.weight < 1))


def test_linear_field_is_interpolated_exactly_and_gives_the_analytic_swirl(mesh_case):
    # Solid-body rotation Omega about z with uniform axial W: S = Omega R / (2 W) for the
    # exact disc. A linear field interpolates exactly onto the faces (owner/neighbour lie
    # on one z-line in the extruded mesh), so only the section's polygon error remains.
    case, mesh = mesh_case
    cc = _cell_centres(case)
    assert cc.shape == mesh.cell_centres.shape
    assert np.abs(cc[:, 2] - mesh.cell_centres[:, 2]).max() < 1e-6  # pyvista: float32
    Omega, W = 0.6, 1.0
    z0 = 0.3
    U = np.column_stack([-Omega * cc[:, 1], Omega * cc[:, 0], W + 0.2 * (cc[:, 2] - z0)])
    for zr in (PLANES_Z_OVER_R[1], PLANES_Z_OVER_R[5]):
        lay = facelayers.face_layer(mesh, zr)
        p = facelayers.layer_plane(mesh, lay, {"U": U})
        uz = W + 0.2 * (lay.z - z0)
        assert p.fields["U"][:, 2] == pytest.approx(np.full(len(p.area), uz), abs=1e-6)
        # exact on the polygon section: compare with the same integrals done on the faces
        r2 = (p.xyz[:, 0] ** 2 + p.xyz[:, 1] ** 2)
        S_faces = Omega * uz * np.sum(r2 * p.area) / (uz**2 * np.sum(p.area))
        S = measures.swirl_number(p.xyz, p.area, p.fields["U"], R=1.0)
        assert S == pytest.approx(S_faces, rel=1e-5)
        # The disc's value, up to the midpoint rule over the tiny mesh's cells and the
        # inscribed polygon (r^2 at face centres: 2.1 % low here).
        assert S == pytest.approx(Omega / (2 * uz), rel=0.03)
        assert S < Omega / (2 * uz)


def test_graded_layer_weights_the_nearer_cell_more(mesh_case):
    # Where the z spacing changes, owner and neighbour sit at different distances from the
    # face: a field linear in z must still come out exact, which a swapped or constant
    # weight would not give.
    case, mesh = mesh_case
    cc = _cell_centres(case)
    layers = np.unique(np.round(mesh.face_centres[:, 2], 6))
    graded = []
    for z in layers:
        lay = facelayers.face_layer(mesh, float(z))
        if lay.faces.size and np.abs(lay.weight - 0.5).min() > 0.02:
            graded.append(lay)
    assert graded, "the tiny mesh has graded z-layers (port edge, head)"
    U = np.column_stack([np.zeros(len(cc)), np.zeros(len(cc)), 3.0 * cc[:, 2] + 1.0])
    for lay in graded[:5]:
        p = facelayers.layer_plane(mesh, lay, {"U": U})
        assert p.fields["U"][:, 2] == pytest.approx(3.0 * lay.z + 1.0, abs=1e-5)


def test_fields_are_read_uniform_and_nonuniform(mesh_case, tmp_path):
    case, mesh = mesh_case
    n = mesh.cell_centres.shape[0]
    u0 = facelayers.read_internal_field(case / "0/U", n)
    assert u0.shape == (n, 3) and np.all(u0 == u0[0])
    vals = np.arange(3 * n, dtype=float).reshape(n, 3) / 7.0
    body = "\n".join(f"({a:.12g} {b:.12g} {c:.12g})" for a, b, c in vals)
    f = tmp_path / "V"
    f.write_text("FoamFile\n{\n    format ascii;\n    class volVectorField;\n}\n"
                 f"dimensions [0 1 -1 0 0 0 0];\ninternalField nonuniform List<vector>\n{n}\n"
                 f"(\n{body}\n)\n;\nboundaryField\n{{\n}}\n")
    assert facelayers.read_internal_field(f, n) == pytest.approx(vals, rel=1e-11)
    with pytest.raises(MissingData, match="values for"):
        facelayers.read_internal_field(f, n + 1)
    f.write_text("FoamFile\n{\n    format binary;\n}\ninternalField nonuniform List<vector>\n")
    with pytest.raises(MissingData, match="binary"):
        facelayers.read_internal_field(f, n)
