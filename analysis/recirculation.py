"""Recirculation zones: the connected regions of reversed mean axial flow, V_z < 0.

A zone is a set of mesh cells with V_z < 0 that share points (VTK's connectivity filter on
the thresholded cells). For each zone: its volume (the sum of its cells' volumes), its axial
and radial extent (over its cell centres), its volume centroid, the share of the
circumference it covers (of the 10-degree sectors that the mesh's cells within its r and z
range reach), its most negative V_z, and its kind, named from where it lies:

- ``toroidal``: in the cylinder, reaching the liner (r > 0.85 R) and starting within 1 R of
  the port edge z = 0: the separation bubble behind the port edge;
- ``liner``: reaching the liner further downstream;
- ``central``: in the cylinder and on the axis (r < 0.15 R): vortex breakdown;
- ``piston_step``: in the inlet annulus (r > R) below the piston top, before the piston's
  forward-facing step (ports partly open);
- ``piston_top``: on the piston top (within 0.25 R of it, r < R);
- ``head``: within 1 R below the cylinder head (the corner where the flow turns into the
  exhaust pipe);
- ``port``: elsewhere below z = 0; ``exhaust``: beyond the head; ``cylinder``: the rest.

Lengths in R, velocities in V_b. The mesh is a VTK/pyvista unstructured grid with the mean
velocity as cell data; the geometry comes in as a ``Geometry`` record.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pyvista as pv
from numpy.typing import ArrayLike

LINER_R = 0.85
AXIS_R = 0.15
PORT_EDGE_REACH = 1.0
PISTON_REACH = 0.25
HEAD_REACH = 1.0
SECTORS = 36  # circumference coverage is counted in 10-degree sectors


@dataclass(frozen=True)
class Geometry:
    R: float = 1.0
    L_c: float = 10.0
    z_piston: float = -1.0  # the piston top, -h * opening


@dataclass(frozen=True)
class Zone:
    kind: str
    volume: float
    z_min: float
    z_max: float
    r_min: float
    r_max: float
    z_centroid: float
    r_centroid: float
    circumference_fraction: float  # share of the 10-degree sectors around it it reaches
    Vz_min: float
    cells: int

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Recirculation:
    """All zones, largest first, and the total reversed volume; ``min_volume`` is the size
    below which zones are only counted (a mean field's noise makes single-cell zones)."""

    zones: tuple[Zone, ...]
    total_volume: float
    small_zones: int
    small_volume: float
    min_volume: float

    def as_dict(self) -> dict:
        return {"zones": [z.as_dict() for z in self.zones], "total_volume": self.total_volume,
                "small_zones": self.small_zones, "small_volume": self.small_volume,
                "min_volume": self.min_volume}


def zone_kind(r_min: float, r_max: float, z_min: float, z_c: float, r_c: float,
              geo: Geometry) -> str:
    """The name of a zone from where it lies (see the module's docstring)."""
    R = geo.R
    if z_c > geo.L_c:
        return "exhaust"
    if z_c < 0.0:
        if r_c > R and z_c < geo.z_piston:
            return "piston_step"
        if r_c < R and z_min < geo.z_piston + PISTON_REACH * R:
            return "piston_top"
        return "port"
    if r_max > LINER_R * R:
        return "toroidal" if z_min < PORT_EDGE_REACH * R else "liner"
    if r_min < AXIS_R * R and z_c < geo.L_c - HEAD_REACH * R:
        return "central"
    if z_c > geo.L_c - HEAD_REACH * R:
        return "head"
    return "cylinder"


def find_zones(centres: ArrayLike, volumes: ArrayLike, Vz: ArrayLike, labels: ArrayLike,
               geo: Geometry, min_volume: float = 1e-3,
               bounds: ArrayLike | None = None) -> Recirculation:
    """The zones from per-cell arrays: cell centres (N, 3), volumes (N,), V_z (N,) and a zone
    label per cell (N,; -1 for a cell with V_z >= 0), as the connectivity filter gives it.

    ``bounds`` (N, 4): each cell's r_min, r_max, z_min, z_max over its vertices. A zone's
    extent is then that of its cells' faces, the midpoint between its last cell centre and
    the next one outside (without, that of its cell centres: short by up to a cell)."""
    c = np.asarray(centres, dtype=float)
    vol = np.asarray(volumes, dtype=float)
    vz = np.asarray(Vz, dtype=float)
    lab = np.asarray(labels)
    r = np.hypot(c[:, 0], c[:, 1])
    b = (np.column_stack([r, r, c[:, 2], c[:, 2]]) if bounds is None
         else np.asarray(bounds, dtype=float))
    sector = np.floor((np.arctan2(c[:, 1], c[:, 0]) + np.pi) / (2 * np.pi) * SECTORS)
    zones, small_n, small_v = [], 0, 0.0
    for k in np.unique(lab[lab >= 0]):
        m = lab == k
        v = float(np.sum(vol[m]))
        if v < min_volume:
            small_n += 1
            small_v += v
            continue
        z_c = float(np.sum(c[m, 2] * vol[m]) / v)
        r_c = float(np.sum(r[m] * vol[m]) / v)
        zr = (float(b[m, 0].min()), float(b[m, 1].max()))
        zz = (float(b[m, 2].min()), float(b[m, 3].max()))
        # against the sectors that the mesh's own cells in the zone's r and z span hold,
        # so that a mesh with fewer cells around than sectors still reaches 1
        span = (r >= r[m].min()) & (r <= r[m].max()) & (c[:, 2] >= c[m, 2].min()) & (
            c[:, 2] <= c[m, 2].max())
        cover = float(np.unique(sector[m]).size) / float(np.unique(sector[span]).size)
        zones.append(Zone(zone_kind(zr[0], zr[1], zz[0], z_c, r_c, geo), v, zz[0], zz[1],
                          zr[0], zr[1], z_c, r_c, cover, float(vz[m].min()), int(m.sum())))
    zones.sort(key=lambda z: -z.volume)
    total = float(np.sum(vol[lab >= 0]))
    return Recirculation(tuple(zones), total, small_n, small_v, min_volume)


def recirculation_zones(mesh, geo: Geometry, field: str = "UMean",
                        min_volume: float = 1e-3) -> Recirculation:
    """Zones of V_z < 0 of the cell field ``field`` of a pyvista grid (lengths in R)."""
    u = np.asarray(mesh.cell_data[field], dtype=float)
    sized = mesh.compute_cell_sizes(length=False, area=False, volume=True)
    vol = np.abs(np.asarray(sized.cell_data["Volume"], dtype=float))
    centres = np.asarray(mesh.cell_centers().points, dtype=float)
    labels = np.full(u.shape[0], -1)
    neg = np.nonzero(u[:, 2] < 0.0)[0]
    if neg.size:
        sub = mesh.extract_cells(neg)
        sub.cell_data["_id"] = neg
        # regions of cells that share a point; the filter keeps the cell data it was given
        conn = sub.connectivity(extraction_mode="all")
        labels[np.asarray(conn.cell_data["_id"])] = np.asarray(conn.cell_data["RegionId"])
    return find_zones(centres, vol, u[:, 2], labels, geo, min_volume, cell_bounds(mesh))


def cell_bounds(mesh) -> np.ndarray:
    """(N, 4): r_min, r_max, z_min, z_max of each cell's vertices (a cell crossing the axis
    has r_min 0 only if a vertex lies on it: good enough for an extent)."""
    grid = mesh if isinstance(mesh, pv.UnstructuredGrid) else mesh.cast_to_unstructured_grid()
    conn = np.asarray(grid.cell_connectivity)
    start = np.asarray(grid.cell_offsets)[:-1]
    p = np.asarray(grid.points, dtype=float)[conn]
    rp = np.hypot(p[:, 0], p[:, 1])
    return np.column_stack([np.minimum.reduceat(rp, start), np.maximum.reduceat(rp, start),
                            np.minimum.reduceat(p[:, 2], start),
                            np.maximum.reduceat(p[:, 2], start)])
