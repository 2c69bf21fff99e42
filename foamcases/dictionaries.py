"""Fill foamcases/templates/ from a CaseSpec, write a case directory, check it with PyFoam."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from outdirs import check_target, made_by, replacing

from . import __version__, runner
from .build import library_file
from .caserecord import CaseRecord, InitFrom
from .lock import holder as lock_holder
from .mesh import allrun_mesh_step, blockmesh_fields
from .models import model as les_model
from .paths import check_foam_path
from .resolved import mesh_dictionaries
from .spec import MONITOR_OVER_R, PLANES_Z_OVER_R, PROFILE_PLANES, CaseSpec

# Package data (pyproject.toml), so a wheel install writes cases as the checkout does.
TEMPLATES = Path(__file__).resolve().parent / "templates"
DICTIONARIES = (
    "system/blockMeshDict",
    "system/controlDict",
    "system/fvSchemes",
    "system/fvSolution",
    "system/decomposeParDict",
    "constant/transportProperties",
    "constant/turbulenceProperties",
    "0/U",
    "0/p",
    "0/k",
    "0/nut",
)
SCRIPTS = ("Allrun", "Allclean", "job.slurm")
# Planes sit a hair above their nominal z so a plane never coincides with a layer of faces.
PLANE_OFFSET = 1e-6
# Points along a profile line (x from -R to R at y = 0).
LINE_POINTS = 201


class CaseExistsError(FileExistsError):
    pass


class CaseWriteError(RuntimeError):
    """The case could not be written (a full disk, a read-only place); nothing was replaced."""


def render(text: str, values: dict[str, object]) -> str:
    """Replace @{name} placeholders; an unknown or missing name is an error, not a blank."""
    out = text
    for key, val in values.items():
        out = out.replace("@{" + key + "}", str(val))
    if "@{" in out:
        start = out.index("@{")
        name = out[start:out.index("}", start) + 1]
        raise KeyError(f"template placeholder left unfilled: {name}")
    return out


def decomposition(np_: int) -> tuple[int, int, int]:
    """Hierarchical split: slabs along the cylinder axis, then halves across it."""
    nx = ny = 1
    nz = np_
    while nz > 8 and nz % 2 == 0:
        if nx <= ny:
            nx *= 2
        else:
            ny *= 2
        nz //= 2
    return nx, ny, nz


def library_path() -> Path:
    return library_file()  # built by `python -m foamcases build-models`


def _vec(*c: float) -> str:
    return " ".join(f"{x:.10g}" for x in c)


# Every model has a k field (MSM registers its test-filter energy k_t under that name).
SAMPLE_FIELDS = "U UMean UPrime2Mean p pMean nut nutMean k kMean"


def _average_fields(spec: CaseSpec | None = None) -> str:
    names = [("U", True), ("p", True), ("nut", False), ("k", False)]
    if spec is not None and spec.wall_stats:
        names += [("wallShearStress", False), ("yPlus", False)]
    return "\n".join(
        f"            {n} {{ mean on; prime2Mean {'on' if p2 else 'off'}; base time; }}"
        for n, p2 in names
    )


def plane_dicts(spec: CaseSpec) -> str:
    out = []
    for k, zr in enumerate(PLANES_Z_OVER_R):
        z = zr * spec.R + PLANE_OFFSET * spec.R
        out.append(
            f"            z{k}\n            {{\n                type cuttingPlane;\n"
            f"                planeType pointAndNormal;\n"
            f"                pointAndNormalDict {{ point ({_vec(0, 0, z)}); normal (0 0 1); }}\n"
            f"                interpolate false;\n            }}"
        )
    out.append(
        "            meridional\n            {\n                type cuttingPlane;\n"
        "                planeType pointAndNormal;\n"
        f"                pointAndNormalDict {{ point ({_vec(0, PLANE_OFFSET * spec.R, 0)}); "
        "normal (0 1 0); }\n"
        "                interpolate false;\n            }"
    )
    return "\n".join(out)


# Wall shear stress and y+ of the first cells of every wall patch, every step (so that
# fieldAverage can average them; it runs after them, being listed after them). Each is one
# boundary field: about 1 % more time per step on tiny and 1-2 % more disk per write.
WALL_FUNCTIONS = """
    // Wall shear stress and y+ on every wall patch, every step (averaged by fieldAverage).
    wallShearStress
    {
        type            wallShearStress;
        libs            ("libfieldFunctionObjects.so");
        executeControl  timeStep;
        writeControl    writeTime;
        log             false;
    }
    yPlus
    {
        type            yPlus;
        libs            ("libfieldFunctionObjects.so");
        executeControl  timeStep;
        writeControl    writeTime;
        log             false;
    }
"""


def wall_functions(spec: CaseSpec) -> str:
    return WALL_FUNCTIONS if spec.wall_stats else ""


def plane_series(spec: CaseSpec) -> str:
    """The planes z_1 and z_3 with the instantaneous U every plane_series_T from T_1, in
    postProcessing/planeSeries/<t>/ (vortex-core motion and POD); empty when off."""
    if spec.plane_series_T is None:
        return ""
    body = []
    for k in (1, 3):
        z = PLANES_Z_OVER_R[k] * spec.R + PLANE_OFFSET * spec.R
        body.append(
            f"            z{k}\n            {{\n                type cuttingPlane;\n"
            f"                planeType pointAndNormal;\n"
            f"                pointAndNormalDict {{ point ({_vec(0, 0, z)}); normal (0 0 1); }}\n"
            f"                interpolate false;\n            }}")
    interval = spec.plane_series_T * spec.t_scale
    return (
        f"\n    // z_1 and z_3 every {spec.plane_series_T:g} in T from T_1 (vortex-core motion,"
        " POD)."
        "\n    planeSeries\n    {\n        type            surfaces;\n"
        '        libs            ("libsampling.so");\n'
        f"        timeStart       {spec.start_average:.10g};\n"
        "        writeControl    runTime;\n"
        f"        writeInterval   {interval:.10g};\n"
        "        surfaceFormat   vtk;\n        interpolationScheme cellPoint;\n"
        "        fields          (U);\n        surfaces\n        (\n"
        + "\n".join(body) + "\n        );\n    }")


def line_dicts(spec: CaseSpec) -> str:
    out = []
    for k in PROFILE_PLANES:
        z = PLANES_Z_OVER_R[k] * spec.R
        out.append(
            f"            z{k}\n            {{\n                type uniform;\n"
            f"                axis x;\n                start ({_vec(-spec.R, 0, z)});\n"
            f"                end ({_vec(spec.R, 0, z)});\n"
            f"                nPoints {LINE_POINTS};\n            }}"
        )
    # Just inside the liner, for the separation zone (sign of the mean V_z next to the wall).
    rw = spec.R * 0.98
    out.append(
        "            wall\n            {\n                type uniform;\n"
        f"                axis z;\n                start ({_vec(rw, 0, 0)});\n"
        f"                end ({_vec(rw, 0, spec.L_c)});\n"
        f"                nPoints {4 * LINE_POINTS};\n            }}"
    )
    return "\n".join(out)


def inlet_u(spec: CaseSpec, centres=None) -> str:
    """The inlet's U entry: cylindricalInletVelocity, or with an inlet turbulence intensity
    turbulentInlet around the same mean, given per face (its face centres from the mesh)."""
    if spec.inlet_intensity > 0 and centres is not None:
        phi = np.arctan2(centres[:, 1], centres[:, 0])
        ref = np.column_stack([-spec.V_r_i * np.cos(phi) - spec.V_theta_i * np.sin(phi),
                               -spec.V_r_i * np.sin(phi) + spec.V_theta_i * np.cos(phi),
                               np.zeros_like(phi)])
        vals = "\n".join(f"({a:.10g} {b:.10g} {c:.10g})" for a, b, c in ref)
        i = spec.inlet_intensity
        field = f"nonuniform List<vector>\n{len(ref)}\n(\n{vals}\n)"
        lines = [
            "// White noise of intensity I (rms of each component = I |U_i|) about the",
            "// The inlet velocity at each face centre.",
            "type            turbulentInlet;",
            f"fluctuationScale ({i:g} {i:g} {i:g});",
            "alpha           0.1;",
            f"referenceField  {field};",
            f"value           {field};",
        ]
    else:
        lines = [
            "type            cylindricalInletVelocity;",
            "origin          (0 0 0);",
            "axis            (0 0 1);",
            "axialVelocity   constant 0;",
            f"radialVelocity  constant {-spec.V_r_i:.10g};",
            f"rpm             constant {spec.rpm:.10g};",
            "value           uniform (0 0 0);",
        ]
    return "\n".join("        " + s for s in lines)


def template_values(spec: CaseSpec, case_name: str, t_start: float = 0.0) -> dict[str, object]:
    m = les_model(spec.model)
    libs = ""
    if m.own_library:
        lib = library_path()
        if not lib.exists():
            raise FileNotFoundError(
                f"model {spec.model} needs the project's LES library {lib}: "
                "run `python -m foamcases build-models` first"
            )
        libs = f'"{lib}"'
    u_speed = math.hypot(spec.V_r_i, spec.V_theta_i)
    k_inlet = 1.5 * (spec.inlet_intensity * u_speed) ** 2
    vals: dict[str, object] = {
        "version": __version__,
        "case_name": case_name,
        "t_scale": f"{spec.t_scale:g}",
        "T_1": spec.T_1,
        "T_2": spec.T_2,
        "end_time": f"{spec.end_time:.10g}",
        "dt": f"{spec.dt_initial:.6g}",
        "write_control": "runTime",
        "write_interval": f"{spec.write_interval:.10g}",
        "write_interval_T": spec.write_interval_T,
        "write_precision": 12,
        "max_co": spec.max_co,
        "libs": libs,
        "start_average": f"{spec.start_average:.10g}",
        "average_fields": _average_fields(spec),
        "wall_functions": wall_functions(spec),
        "plane_series": plane_series(spec),
        "monitor": _vec(*(c * spec.R for c in MONITOR_OVER_R)),
        "sample_fields": SAMPLE_FIELDS,
        "planes": plane_dicts(spec),
        "lines": line_dicts(spec),
        "div_U": "linear",
        "n_correctors": 2,
        "n_nonorth": 0,
        "np": spec.np,
        "decomp_n": _vec(*decomposition(spec.np)),
        "Re": f"{spec.Re:g}",
        "nu": f"{spec.nu:.10g}",
        "model_doc": m.doc,
        "les_model": m.foam_type,
        "model_coeffs": "\n".join("    " + s for s in m.coeffs.splitlines()),
        "V_r_i": spec.V_r_i,
        "V_theta_i": spec.V_theta_i,
        "rpm": f"{spec.rpm:.6g}",
        "inlet_U": inlet_u(spec),
        "intensity": spec.inlet_intensity,
        "k_init": f"{max(k_inlet, 1e-8):.6g}",
        "k_inlet": f"{k_inlet:.6g}",
        "cells": spec.cells,
        "steps": spec.steps_from(t_start),
    }
    vals.update(blockmesh_fields(spec))
    # Cluster estimate, from benchmarks/foamcases_cost.md (core seconds per cell-step).
    core_s = spec.cells * spec.steps_from(t_start) * CORE_SECONDS_PER_CELL_STEP
    hours = core_s / 3600.0
    wall_h = max(1.0, 1.5 * hours / spec.np)
    vals["core_hours"] = f"{hours:.3g}"
    vals["wall_limit"] = f"{int(wall_h):d}:{int((wall_h % 1) * 60):02d}:00"
    return vals


# Measured on the 2-core development machine (benchmarks/foamcases_cost.md).
CORE_SECONDS_PER_CELL_STEP = 3.6e-6  # coarse, developed flow: 2 ranks 3.59e-6, serial 3.53e-6


def check_with_pyfoam(path: Path) -> None:
    """Parse a written dictionary with PyFoam; a syntax error is raised, not written silently."""
    from PyFoam.RunDictionary.ParsedParameterFile import ParsedParameterFile

    try:
        parsed = ParsedParameterFile(str(path), noHeader=False)
        _ = parsed.content
    except Exception as exc:  # PyFoam raises its own parse errors
        raise ValueError(f"generated dictionary {path} is not valid OpenFOAM syntax: {exc}") \
            from exc


def map_step(init: InitFrom | None) -> str:
    """Allrun's mapFields line for a case started from another case's fields."""
    if init is None:
        return "# (starts from the uniform fields of 0/)"
    t, src = init.time, init.case
    return (f"# Start from {src} at t = {t}: its fields mapped onto this mesh.\n"
            "if [ ! -f .mapped ]; then\n"
            f"    rm -rf '{t}' && cp -r 0 '{t}'\n"
            f"    step mapFields mapFields '{src}' -sourceTime '{t}' -consistent\n"
            f"    rm -rf '{t}'/*Mean '{t}'/*Prime2Mean '{t}'/*_0 '{t}'/uniform '{t}'/Co\n"
            f"    echo '{src} {t}' > .mapped\n"
            "fi")


def write_case(spec: CaseSpec, case_dir: Path, force: bool = False, check: bool = True,
               init_from: InitFrom | None = None) -> Path:
    """Write a complete case directory. Refuses an existing directory unless force.

    init_from: the source case (initial.check_source) whose fields the run maps onto this
    mesh before the solver starts.

    The case is written (and meshed, when writing needs the mesh) into a temporary sibling
    that replaces the old case only once it is complete (outdirs.replacing): force replaces
    a foamcases case, nothing else, and never one being run."""
    final = check_target(case_dir, "CASE_DIR")
    check_foam_path(final, "CASE_DIR")
    if final.is_dir() and any(final.iterdir()):
        if not force:
            raise CaseExistsError(f"CASE_DIR {case_dir} exists and is not empty: choose "
                                  "another directory, or pass --force to replace it")
        busy = made_by(final) == "foamcases" and lock_holder(final)
        if busy:
            raise CaseExistsError(f"CASE_DIR {case_dir} is being run by {busy}: not replaced")
    existed = final.exists()
    try:
        with replacing(case_dir, "CASE_DIR", "foamcases", force) as tmp:
            _fill(spec, tmp, final.name, check, init_from)
            # The logs of a step run while writing name the temporary directory.
            for log in tmp.glob("log.*"):
                log.write_text(log.read_text(errors="replace").replace(str(tmp), str(final)))
    except OSError as exc:
        if isinstance(exc, CaseExistsError):
            raise
        left = "the old case is left as it was" if existed else "nothing is left behind"
        where = f" ({exc.filename})" if exc.filename else ""
        raise CaseWriteError(f"CASE_DIR {case_dir} could not be written: "
                             f"{exc.strerror or exc}{where}; {left}") from exc
    return final


def _fill(spec: CaseSpec, case_dir: Path, name: str, check: bool,
          init_from: InitFrom | None) -> None:
    """Every file of the case called name, written into the (empty) directory case_dir."""
    values = template_values(spec, name, float(init_from.time) if init_from else 0.0)
    values["map_step"] = map_step(init_from)
    values["mesh_step"] = allrun_mesh_step(spec)
    case_dir.mkdir(parents=True, exist_ok=True)
    for rel in DICTIONARIES:
        text = render((TEMPLATES / rel).read_text(), values)
        out = case_dir / rel
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
        if check and rel != "system/blockMeshDict":  # large and regular; blockMesh checks it
            check_with_pyfoam(out)
    write_mesh_dictionaries(spec, case_dir)
    for rel in SCRIPTS:
        out = case_dir / rel
        out.write_text(render((TEMPLATES / rel).read_text(), values))
        out.chmod(0o755)
    if spec.inlet_intensity > 0:
        # turbulentInlet needs its mean per face: mesh now, then write U with the face centres.
        values["inlet_U"] = inlet_u(spec, runner.inlet_face_centres(case_dir, spec))
        (case_dir / "0/U").write_text(render((TEMPLATES / "0/U").read_text(), values))
    (case_dir / "case.foam").write_text("")  # for ParaView and pyvista's OpenFOAM reader
    CaseRecord.new(spec, name, init_from).write(case_dir)


def write_mesh_dictionaries(spec: CaseSpec, case_dir: Path) -> None:
    """The resolved family's topoSet and refineMesh dictionaries (foamcases.resolved)."""
    for rel, text in mesh_dictionaries(spec).items():
        (case_dir / rel).write_text(f"// Generated by foamcases {__version__} "
                                    "(foamcases/resolved.py).\n" + text)
