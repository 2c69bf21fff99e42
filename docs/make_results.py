"""Build the results pages of docs/ from the committed benchmark results alone.

    python docs/make_results.py [--check]

Each page PAGE.md is generated from its template PAGE.in.md (the prose) and the files in
benchmarks/results/ (JSON, CSV and the generated tables). A placeholder @{EXPR} or
@{EXPR|FMT} is replaced by the value of the Python expression EXPR, evaluated with the
look-up functions below (tg3d("tg3d_sph_128").E_err_max, pen("cyl_re1_200").drag_coefficient,
conv(64).linf_max, table("tg3d"), ...), formatted with FMT: a format() spec, with a leading
"%" for a fraction shown in per cent ("%.1f": 0.0289 -> 2.9); without FMT a float is shown
with 3 significant digits. A table(...) placeholder is a whole Markdown table.
--check rebuilds every page in memory and fails if a committed page differs (a test runs it).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import re
import sys
import textwrap
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
RESULTS = ROOT / "benchmarks" / "results"
EXPERIMENTS = ROOT / "experiments" / "results"  # probes that found a negative result
PAGES = ("results-hrsph.md", "cost.md", "les-models.md")
# Pages whose placeholders are whole tables or short numbers: their prose is kept as written.
KEEP_LINES = ("les-models.md",)
PLACEHOLDER = re.compile(r"@\{([^{}]+?)\}")


class Row(dict[str, Any]):
    """One result row; its keys are also attributes (row.E_err_max)."""

    def __getattr__(self, key: str) -> Any:
        try:
            return self[key]
        except KeyError:
            raise AttributeError(f"result row has no {key!r} (keys: {', '.join(self)})") \
                from None


def _json(name: str) -> Any:
    return json.loads((RESULTS / name).read_text())


def _csv(name: str) -> list[Row]:
    with (RESULTS / name).open() as fh:
        return [Row({k: _number(v) for k, v in r.items()}) for r in csv.DictReader(fh)]


def _number(s: str) -> Any:
    try:
        return int(s)
    except ValueError:
        pass
    try:
        return float(s)
    except ValueError:
        return s


def _md_table(name: str) -> list[Row]:
    """The first Markdown table of a generated report, as rows keyed by its header."""
    lines = [s for s in (RESULTS / name).read_text().splitlines() if s.startswith("|")]
    head: list[str] = []
    for c in (c.strip() for c in lines[0].strip("|").split("|")):
        head.append(c if c not in head else f"{c} #{head.count(c) + 1}")  # a repeated header
    return [Row(zip(head, (_number(c.strip()) for c in s.strip("|").split("|")), strict=True))
            for s in lines[2:]]


def _one(rows: Iterable[Row], source: str, **match: Any) -> Row:
    hits = [r for r in rows if all(_matches(r.get(k), v, k in PREFIX_KEYS)
                                   for k, v in match.items())]
    if len(hits) != 1:
        raise KeyError(f"{source}: {len(hits)} rows match {match}")
    return hits[0]


PREFIX_KEYS = ("variant", "scheme", "what")  # matched by their start ("filter 0", "edac")


def _matches(value: Any, want: Any, prefix: bool) -> bool:
    if prefix and isinstance(want, str) and isinstance(value, str):
        return value.startswith(want)
    return value == want


class Results:
    """Every committed result the pages read, loaded once."""

    def __init__(self) -> None:
        self.hard = {name: [Row(r) for r in _json(f"hrsph_hard_{name}.json")]
                     for name in ("dsl", "tg3d", "isotropic")}
        self.penal = {k: Row(v, **v["parameters"]["case"])
                      for k, v in _json("hrsph_penal_results.json").items()}
        self.sections = {name: [Row(r) for r in _json(f"hrsph_{name}.json")["rows"]]
                         for name in ("convergence", "reynolds", "pysph", "throughput",
                                      "memory")}
        self.malloc = _md_table("hrsph_memory.md")
        self.fd4 = _md_table(EXPERIMENTS / "hrsph_tg3d_fd4_probe.md")
        self.cost_rows = _csv("foamcases_cost.csv")
        self.report_speed = _md_table("analysis_report_speed.md")
        self.doem = _json("doem_coefficients.json")
        engine = RESULTS / "doem_compare" / "summary.json"
        self.doem_engine = json.loads(engine.read_text()) if engine.exists() else None

    # -- look-ups used by the templates -------------------------------------------------------
    def tg3d(self, label: str) -> Row:
        return _one(self.hard["tg3d"], "tg3d", label=label)

    def dsl(self, label: str) -> Row:
        return _one(self.hard["dsl"], "dsl", label=label)

    def iso(self, label: str) -> Row:
        return _one(self.hard["isotropic"], "isotropic", label=label)

    def pen(self, label: str) -> Row:
        return self.penal[label]

    def conv(self, n: int, variant: str = "default") -> Row:
        return _one(self.sections["convergence"], "convergence", n=n, variant=variant)

    def rey(self, re_: float, variant: str = "default") -> Row:
        return _one(self.sections["reynolds"], "reynolds", re=re_, variant=variant)

    def pysph(self, scheme: str, nx: int) -> Row:
        return _one(self.sections["pysph"], "pysph", scheme=scheme, nx=nx)

    def thr(self, dim: int, n: int, what: str) -> Row:
        return _one(self.sections["throughput"], "throughput", dim=dim, n=n, what=what)

    def rss(self, n: int) -> Row:
        return _one(self.sections["memory"], "memory", n=n)

    def mem(self, malloc: str, pair: int) -> Row:
        return [r for r in self.malloc if r["malloc"] == malloc][pair]

    def fd4_row(self, label: str) -> Row:
        return _one(self.fd4, "fd4 probe", run=label)

    def cost(self, preset: str, ranks: int) -> Row:
        return _one(self.cost_rows, "foamcases_cost", preset=preset, ranks=ranks)

    def namespace(self) -> dict[str, Any]:
        return {"tg3d": self.tg3d, "dsl": self.dsl, "iso": self.iso, "pen": self.pen,
                "conv": self.conv, "rey": self.rey, "pysph": self.pysph, "thr": self.thr,
                "rss": self.rss, "mem": self.mem, "fd4": self.fd4_row, "cost": self.cost,
                "doem": self.doem,
                "speed": self.report_speed[0], "ISO_FAILED": ISO_FAILED, "table": self.table,
                "order": order,
                "log2": math.log2, "sqrt": math.sqrt, "abs": abs, "max": max, "min": min,
                "str": str}

    # -- tables --------------------------------------------------------------------------------
    def table(self, name: str) -> str:
        text = TABLES[name](self)
        if name in PENAL_LABELS:
            secs = sorted({self.pen(k).section for k in PENAL_LABELS[name]})
            text += ("\n\nRe-run: `python benchmarks/hrsph_penalisation.py --sections "
                     + " ".join(secs) + "`.")
        return text


def order(ns: list[float], errs: list[float]) -> float:
    """Least-squares order p of err ~ n^-p."""
    xs = [math.log(n) for n in ns]
    ys = [math.log(e) for e in errs]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    return -sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / \
        sum((x - mx) ** 2 for x in xs)


def fmt(value: Any, spec: str | None = None) -> str:
    if value is None:
        return ""
    if spec:
        if spec.startswith("%"):
            return format(value * 100.0, spec[1:])
        return format(value, spec)
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def md_table(head: list[str], rows: list[list[str]], align: str | None = None) -> str:
    align = align or "l" + "r" * (len(head) - 1)
    sep = ["---:" if a == "r" else "---" for a in align]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(sep) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def pct(v: float | None, spec: str = ".2f") -> str:
    return "" if v is None else f"{v * 100:{spec}} %"


def wall(v: float) -> str:
    return f"{v:.0f}" if v >= 100 else f"{v:.2g}" if v < 10 else f"{v:.3g}"


def failed_at(row: Row, t_key: str = "t") -> str:
    """'failed at t = ...' from a row's status and verdict."""
    m = re.search(r"failed at t = ([0-9.]+)", row.get("verdict", "") or "")
    if m:
        return f"failed at t = {float(m.group(1)):.3g}"
    return f"failed at t = {row[t_key]:.3g}" if t_key in row else "failed"


def _tg2d(r: Results) -> str:
    rows = []
    for n in (16, 32, 64, 128, 256):
        d = r.conv(n)
        try:
            f0 = pct(r.conv(n, "filter 0").linf_max)
        except KeyError:
            f0 = ""
        rows.append([str(n), pct(d.linf_max), f0, wall(d.wall_seconds)])
    return md_table(["n", "max L_inf (default filter)", "max L_inf (no filter)", "wall s"], rows)


def _tg2d_variants(r: Results) -> str:
    rows = []
    for d in r.sections["convergence"]:
        if d.variant in ("default",) or d.variant.startswith("filter 0"):
            continue
        state = pct(d.linf_max) if d.status == "completed" else \
            f"unstable at t = {d.t:.3g} (L_inf {pct(d.linf_max, '.0f')})"
        rows.append([str(d.n), d.variant, fmt(d.ma), state, wall(d.wall_seconds)])
    return md_table(["n", "variant", "Ma", "max L_inf", "wall s"], rows, "lllrr")


def _reynolds(r: Results) -> str:
    rows = []
    for re_ in (1.0, 10.0, 100.0, 1000.0):
        d, f = r.rey(re_), r.rey(re_, "filter 0")
        f0 = pct(f.linf_max) if f.status == "completed" else f"unstable at t = {f.t:.3g}"
        rows.append([f"{re_:g}", pct(d.linf_max), f0, wall(d.wall_seconds)])
    return md_table(["Re", "max L_inf (default)", "max L_inf (no filter)", "wall s"], rows)


def _pysph(r: Results) -> str:
    rows = []
    for label, scheme in (("hrsph_ref (defaults)", "hrSPH"), ("PySPH EDAC", "edac"),
                          ("PySPH WCSPH, M'4 remesh every step", "wcsph")):
        cells = [f"{pct(r.pysph(scheme, nx).linf_max)}, {wall(r.pysph(scheme, nx).wall_seconds)} s"
                 for nx in (50, 100)]
        rows.append([label, *cells])
    return md_table(["code, scheme", "50^2 particles", "100^2 particles"], rows, "lll")


def _throughput(r: Results) -> str:
    rows = []
    for dim, n in ((2, 64), (2, 128), (2, 256), (3, 32), (3, 64)):
        nb = r.thr(dim, n, "full RK3 step + remesh (numba)").particle_steps_per_second
        try:
            npy = f"{r.thr(dim, n, 'full RK3 step + remesh (numpy)').particle_steps_per_second:.2g}"
        except KeyError:
            npy = ""
        rows.append([f"{n}^{dim}", f"{nb:.2g}", npy])
    return md_table(["grid", "numba (particle-steps/s)", "NumPy reference"], rows)


def _interpolation(r: Results) -> str:
    rows = []
    for dim, n in ((2, 256), (3, 64)):
        for op in ("p2m", "m2p"):
            cells = [f"{r.thr(dim, n, f'{op} {w}').ns_per_particle:.0f}"
                     for w in ("solver hot path", "plain compiled loop", "numpy reference")]
            q = r.thr(dim, n, f"{op} solver hot path").quantities
            rows.append([f"{n}^{dim}", f"{op.upper()}, {q} fields", *cells])
    return md_table(["grid", "operation", "hot path (numba)", "plain compiled loop",
                     "NumPy reference"], rows, "llrrr")


PENAL_LABELS = {
    "poiseuille": [f"pois_{m}_{n}" for m in ("heaviside", "smooth") for n in (32, 64, 128, 256)],
    "cylinder": ["cyl_re1_50", "cyl_re1_100", "cyl_re1_200", "cyl_re1_32_a2e-4",
                 "cyl_re1_50_a2e-4", "cyl_re1_100_a2e-4"],
    "cavity": ["cav_re100_64", "cav_re100_100", "cav_re100_200", "cav_re1000_100",
               "cav_re1000_200", "cav_re10000_100"],
    "acoustic": ["ac_300", "ac_600"],
    "pipe": ["pipe_heaviside_24", "pipe_heaviside_32", "pipe_heaviside_48", "pipe_smooth_24",
             "pipe_smooth_32"],
}


def _poiseuille(r: Results) -> str:
    rows = []
    for label in PENAL_LABELS["poiseuille"]:
        d = r.pen(label)
        rows.append([str(d.n), d.mask, f"{d.linf_end:.3g}", f"{d.l2_end:.3g}",
                     f"{d.wall_shift_cells_end:+.2f}", f"{d.drag_x_end:.3f}", str(d.steps),
                     wall(d.wall_seconds)])
    return md_table(["n", "mask", "L_inf / U", "L2 / U", "wall shift (cells, + wider)",
                     "drag / (G fluid mass)", "steps", "wall s"], rows, "llrrrrrr")


def _cylinder(r: Results) -> str:
    rows = []
    for label in PENAL_LABELS["cylinder"]:
        d = r.pen(label)
        rows.append([str(d.n), f"{d.alpha:g}", f"{d.u_mean_end:.3f}",
                     f"{d.drag_over_body_force:.3f}", f"{d.drag_coefficient:.2f}",
                     f"{d.drag_coefficient_sangani_acrivos:.1f}", f"{d.effective_radius:.4f}",
                     f"{d.effective_radius_shift_cells:+.2f}", str(d.steps),
                     wall(d.wall_seconds)])
    return md_table(["n", "alpha", "u_mean", "drag / (G fluid mass)", "K",
                     "K (Sangani-Acrivos)", "effective radius / L", "shift (cells)", "steps",
                     "wall s"], rows)


def _cavity(r: Results) -> str:
    rows = []
    for label in PENAL_LABELS["cavity"]:
        d = r.pen(label)
        rows.append([f"{d.re:g}", str(d.n), f"{d.t:g}", f"{d.u_rms_diff:.3g}",
                     f"{d.u_max_diff:.3g}", f"{d.v_rms_diff:.3g}", f"{d.v_max_diff:.3g}",
                     f"{d.ke_change_last_unit:.2g}",
                     "" if "ke_range_last_span" not in d else f"{d.ke_range_last_span:.2g}",
                     fmt(d.steady), str(d.steps), wall(d.wall_seconds)])
    return md_table(["Re", "n", "t", "u RMS", "u max", "v RMS", "v max",
                     "KE change, last unit", "KE range, last 10 units", "steady test",
                     "steps", "wall s"], rows)


def _acoustic(r: Results) -> str:
    rows = []
    for label in PENAL_LABELS["acoustic"]:
        d = r.pen(label)
        rows.append([str(d.n), f"{d.length / d.n:.4f}",
                     *(f"{d[k]:.2f}" for k in ("err_90_direct", "err_90_reflected",
                                               "err_135_direct", "err_135_reflected",
                                               "err_180_all")),
                     str(d.steps), wall(d.wall_seconds)])
    return md_table(["n", "h", "90 direct", "90 reflected", "135 direct", "135 reflected",
                     "180", "steps", "wall s"], rows)


def _pipe(r: Results) -> str:
    rows = []
    for label in PENAL_LABELS["pipe"]:
        d = r.pen(label)
        rows.append([str(d.n), d.mask, f"{d.linf_end:.3f}", f"{d.u_centre_end:.3f}",
                     f"{d.wall_shift_cells_end:+.2f}", f"{d.curvature_ratio_end:.4f}",
                     f"{d.drag_over_body_force:.4f}", wall(d.wall_seconds)])
    return md_table(["n", "mask", "L_inf / U", "u centre", "wall shift (cells)",
                     "curvature / exact", "drag / (G fluid mass)", "wall s"], rows, "llrrrrrr")


def _dsl(r: Results) -> str:
    names = {"dsl_sph_100": "hrSPH 100^2", "dsl_sph_200": "hrSPH 200^2",
             "dsl_sph_400": "hrSPH 400^2", "dsl_sph_100_filter0": "hrSPH 100^2, no filter",
             "dsl_sph_200_filter0": "hrSPH 200^2, no filter",
             "dsl_sph_100_re3000": "hrSPH 100^2, Re = 3000",
             "dsl_ref_256": "spectral 256^2", "dsl_ref_512": "spectral 512^2",
             "dsl_ref_128_re3000": "spectral 128^2, Re = 3000",
             "dsl_ref_256_re3000": "spectral 256^2, Re = 3000"}
    rows = []
    for label, name in names.items():
        d = r.dsl(label)
        if d.status != "completed":
            rows.append([name, f"{d.t_end:g}", failed_at(d), "", "", "", "", "", wall(d.wall_s),
                         f"`{label}`"])
            continue
        second = "" if d.second_core_max is None else f"{d.second_core_max:.2f}"
        rows.append([name, f"{d.t_end:g}", fmt(d.spurious_vortex), second,
                     f"{d.mu_eff_ratio_t1:.4f}", _signed_pct(d.get("E_err_t1")),
                     _signed_pct(d.get("Z_err_t1")), d.get("reference", ""), wall(d.wall_s),
                     f"`{label}`"])
    return md_table(["run", "t_end", "spurious vortex", "strongest second core",
                     "mu_eff/mu at t = 1", "E_k(1) error", "enstrophy(1) error", "against",
                     "wall s", "label"], rows, "lrlrrrrlrl")


def _signed_pct(v: float | None) -> str:
    if v is None:
        return ""
    if abs(v) < 1e-4:
        return f"{v:.1e}"
    return f"{v * 100:+.2f} %"


TG3D_NAMES = {
    "tg3d_ref_256": "spectral 256^3, one octant",
    "tg3d_ref_128": "spectral 128^3",
    "tg3d_ref_64": "spectral 64^3",
    "tg3d_sph_64": "hrSPH 64^3",
    "tg3d_sph_96": "hrSPH 96^3",
    "tg3d_sph_128": "hrSPH 128^3",
    "tg3d_sph_64_m6": "hrSPH 64^3, M'6 remeshing",
    "tg3d_sph_64_remesh2": "hrSPH 64^3, remesh every 2 steps",
    "tg3d_sph_64_remesh4": "hrSPH 64^3, remesh every 4 steps",
    "tg3d_sph_128_remesh2": "hrSPH 128^3, remesh every 2 steps",
    "tg3d_sph_64_f025": "hrSPH 64^3, a quarter of the filter",
}


def _tg3d(r: Results) -> str:
    rows = []
    for label, name in TG3D_NAMES.items():
        d = r.tg3d(label)
        run = f"{wall(d.wall_s)} s, {d.steps} steps, {d.threads} thread(s)"
        if d.status != "completed":
            rows.append([name, _failure(d), "", f"{pct(d.E_err_max, '.1f')} up to then", "", "",
                         run, f"`{label}`"])
            continue
        rows.append([name, f"{d.eps_peak:.5f} ({d.eps_peak_t:.2f})", f"{d.E_k_end:.5f}",
                     pct(d.get("E_err_max"), ".1f"), pct(d.get("eps_err_max"), ".0f"),
                     f"{d.mu_eff_ratio_peak:.4g}", run, f"`{label}`"])
    return md_table(["run", "peak -dE/dt (t)", "E_k(20)", "max E_k error (of E(0))",
                     "max dissipation error (of peak)", "mu_eff/mu at peak", "cost", "label"],
                    rows, "lllrrrll")


def _failure(d: Row) -> str:
    m = re.search(r"grew to ([0-9.]+) times", d.verdict)
    t = d.get("Z_peak_t")
    grow = f" (E_k {m.group(1)} x its minimum)" if m else ""
    return f"failed at t = {t:.3g}{grow}" if t is not None else f"failed{grow}"


TG3D_32 = {
    "tg3d_sph_32": "default",
    "tg3d_sph_32_a04": "half the time step",
    "tg3d_sph_32_ma005": "Ma 0.05 (half the time step too)",
    "tg3d_sph_32_ma02": "Ma 0.2 (twice the time step)",
    "tg3d_sph_32_l2": "Lambda_2 in the stages",
    "tg3d_sph_32_f025": "a quarter of the filter",
    "tg3d_sph_32_f01": "a tenth of the filter",
    "tg3d_sph_32_f0": "no filter",
    "tg3d_sph_32_f0_a04": "no filter, half the step",
    "tg3d_sph_32_f0_a02": "no filter, a quarter of the step",
    "tg3d_sph_32_m6": "M'6 remeshing",
    "tg3d_sph_32_m6_f0": "M'6 remeshing, no filter",
}


def _tg3d_32(r: Results) -> str:
    rows = []
    for label, name in TG3D_32.items():
        d = r.tg3d(label)
        done = d.status == "completed"
        t2 = f"{d.eps_ratio_t2:.2f}" if d.get("eps_ratio_t2") is not None else _failure(d)
        rows.append([name, f"{d.filter:g}", f"{d.acoustic_cfl:g}", f"{d.ma:g}",
                     f"{d.eps_ratio_t1:.2f}", t2,
                     pct(d.E_err_max, ".1f") if done else _failure(d), f"`{label}`"])
    return md_table(["32^3 run", "filter", "c dt / h", "Ma", "t = 1", "t = 2",
                     "max E_k error (of E(0))", "label"], rows, "lrrrrrll")


ISO_NAMES = {
    "iso_dns_re2000": "DNS, Re = 2000", "iso_smag_re2000": "Smagorinsky, Re = 2000",
    "iso_dns_re6000": "DNS, Re = 6000", "iso_smag_re6000": "Smagorinsky, Re = 6000",
    "iso_dns_re10000": "DNS, Re = 1e4", "iso_smag_re10000": "Smagorinsky, Re = 1e4",
    "iso_dns_re2000_filter0": "DNS, Re = 2000, no filter",
    "iso_dns_re600_filter0": "DNS, Re = 600, no filter",
    "iso_smag_re2000_filter0": "Smagorinsky, Re = 2000, no filter",
    "iso_smag_re6000_filter0": "Smagorinsky, Re = 6000, no filter",
}


ISO_FAILED = [k for k in ISO_NAMES if k.endswith("filter0")]


def _isotropic(r: Results) -> str:
    rows = []
    for label, name in ISO_NAMES.items():
        d = r.iso(label)
        rows.append([name, _iso_verdict(d.verdict), f"{d.E_k_end:.4g}", f"{d.tail_slope_end:.2f}",
                     f"{d.lagrangian_cfl_max:.3f}", f"{wall(d.wall_s)} s, {d.steps} steps",
                     f"`{label}`"])
    return md_table(["64^3 run", "verdict", "E_k(end)", "tail slope at the end",
                     "max Lagrangian CFL", "cost", "label"], rows, "llrrrll")


def _iso_verdict(verdict: str) -> str:
    """The verdict without its explanations: stable, or what failed when."""
    if verdict.startswith("stable"):
        return verdict.split(";")[0] + ", no pile-up"
    parts = [f"blow-up at t = {m.group(1)}" for m in re.finditer(r"blow-up at t = ([0-9.]+)",
                                                                 verdict)]
    parts += [f"grid-scale pile-up from t = {m.group(1)}"
              for m in re.finditer(r"grid scale \(.*?\) from t = ([0-9.]+)", verdict)]
    return "failed: " + "; ".join(parts)


def _cost(r: Results) -> str:
    rows = []
    for preset in ("tiny", "coarse", "medium", "paper"):
        s, p = r.cost(preset, 1), r.cost(preset, 2)
        ext = "" if s.basis.startswith("measured") else " (extrapolated)"
        co = "" if s.co_max == "" else f"{max(s.co_max, p.co_max):.2f}"
        rows.append([preset, f"{s.cells:,}".replace(",", " "), f"{s.s_per_step:.2g}{ext}",
                     f"{p.s_per_step:.3g}{ext}", f"{s.dt:.2g}", co, str(s.steps_T0_T2),
                     f"{p.core_h_T0_T2:.3g}", f"{p.wall_min_T25_T30:.3g}"])
    return md_table(["preset", "cells", "s/step serial", "s/step 2 ranks", "dt", "max Co seen",
                     "steps T = 0..30", "core h T = 0..30 (2 ranks)",
                     "wall min T = 25..30 (2 ranks)"], rows)


def _malloc(r: Results) -> str:
    rows = [[str(d[k]) for k in ("malloc", "steps", "wall (s)", "minor page faults",
                                 "peak memory (MB)")] for d in r.malloc]
    return md_table(["malloc", "steps", "wall s", "minor page faults", "peak memory MB"], rows,
                    "lrrrr")


def _doem_coefficients(r: Results) -> str:
    rows = []
    for d in r.doem["runs"]:
        rows.append([
            d["run"], fmt(d["Ck_first"]), fmt(d["Ck_last"]),
            f"{fmt(d['Ck_min'])} .. {fmt(d['Ck_max'])}", str(d["Ck_turns_positive_at_step"] or "-"),
            fmt(d["Ce_first"]), fmt(d["Ce_last"]), f"{fmt(d['Ce_min'])} .. {fmt(d['Ce_max'])}",
            f"{100 * d['cells_m_positive']:.0f} %", f"{100 * d['cells_e_opposite_to_ck']:.0f} %",
            f"{d['Ck_rel_diff']:.1e}, {d['Ce_rel_diff']:.1e}", f"{1e3 * d['s_per_step']:.1f}"])
    return md_table(["run", "Ck step 1", "Ck step 60", "Ck range", "Ck turns positive at step",
                     "Ce step 1", "Ce step 60", "Ce range", "cells m > 0", "cells e/ck < 0",
                     "written vs Python (Ck, Ce)", "ms/step"], rows)


def _doem_engine(r: Results) -> str:
    e = r.doem_engine
    if e is None:
        return ("No comparison run has finished: `python benchmarks/doem_compare.py analyse` "
                "writes its results to benchmarks/results/doem_compare/, and this table is "
                "built from them.")
    runs = e["runs"]
    first = next(iter(runs.values()))["setup"]
    head = ["run", *[f"S z{i}" for i in range(1, 7)], "mean k", "Ck (mean ± std)",
            "Ce (mean ± std)", "Ck < 0", "Ce < 0"]
    rows = []
    for name, d in runs.items():
        S, sem = d["swirl_number"], d["swirl_number_sem"]
        k = d["mean"].get("kMean")
        rows.append([name, *[f"{S[i]:.3f} ± {sem[i]:.3f}" if sem[i] == sem[i] else f"{S[i]:.3f}"
                             for i in range(1, 7)],
                     fmt(k), f"{fmt(d['Ck_mean'])} ± {fmt(d['Ck_std'])}",
                     f"{fmt(d['Ce_mean'])} ± {fmt(d['Ce_std'])}",
                     f"{100 * d['Ck_negative_fraction']:.0f} %",
                     f"{100 * d['Ce_negative_fraction']:.0f} %"])
    text = (f"Mapped from `{first['source']}` at T = {first['source_T']:.4g}, averaged over "
            f"T = {first['T_1']:.4g}..{first['T_2']:.4g}, {first['np']} rank(s); S with its "
            "standard error over the averaging window; Ck and Ce over the steps of the window, "
            "with the fraction of steps where each is negative.\n\n" + md_table(head, rows))
    eff = e.get("against_DOEM") or {}
    if eff:
        rows = [[name, f"{d['max_abs_dS']:.3f}", f"{d['max_abs_dS_over_sem']:.2g}",
                 fmt(d["kMean_ratio"]) if d["kMean_ratio"] else "-"]
                for name, d in sorted(eff.items(), key=lambda kv: -kv[1]["max_abs_dS_over_sem"])]
        text += ("\n\nAgainst DOEM, largest first:\n\n"
                 + md_table(["run", "max abs dS (z1-z6)", "in combined s.e.", "mean k ratio"],
                            rows))
    return text


TABLES: dict[str, Callable[[Results], str]] = {
    "tg2d": _tg2d, "tg2d_variants": _tg2d_variants, "reynolds": _reynolds, "pysph": _pysph,
    "throughput": _throughput, "interpolation": _interpolation, "poiseuille": _poiseuille,
    "cylinder": _cylinder, "cavity": _cavity, "acoustic": _acoustic, "pipe": _pipe,
    "dsl": _dsl, "tg3d": _tg3d, "tg3d_32": _tg3d_32, "isotropic": _isotropic, "cost": _cost,
    "malloc": _malloc, "doem_coefficients": _doem_coefficients, "doem_engine": _doem_engine,
}


def render(template: str, results: Results) -> str:
    ns = results.namespace()

    def sub(m: re.Match[str]) -> str:
        expr, _, spec = m.group(1).partition("|")
        try:
            value = eval(expr, {"__builtins__": {}, **ns})  # noqa: S307 (our own templates)
        except Exception as exc:
            raise ValueError(f"placeholder @{{{m.group(1)}}}: {exc}") from exc
        return value if isinstance(value, str) and not spec else fmt(value, spec or None)

    return PLACEHOLDER.sub(sub, template)


def reflow(text: str, width: int = 95) -> str:
    """Rewrap the prose paragraphs and list items that placeholders made ragged; tables,
    headings, code blocks and indented blocks are left as they are."""
    out: list[str] = []
    para: list[str] = []
    fence = False

    def flush() -> None:
        if para:
            item = para[0].startswith("- ")
            # a number stays with its unit and an equation with its sides
            words = re.sub(r" (%|= )", "\0\\1", " ".join(s.strip() for s in para))
            words = words.replace("= ", "=\0")
            out.extend(w.replace("\0", " ") for w in textwrap.wrap(
                words, width, subsequent_indent="  " if item else "", break_long_words=False,
                break_on_hyphens=False))
            para.clear()

    for line in text.splitlines():
        if line.startswith("```"):
            flush()
            fence = not fence
            out.append(line)
        elif fence or not line.strip() or line.startswith(("|", "#", "    ", "<!--")):
            flush()
            out.append(line)
        elif line.startswith("- ") or (line.startswith("**") and not para):
            flush()
            para.append(line)
        else:
            para.append(line)
    flush()
    return "\n".join(out) + "\n"


def build() -> dict[Path, str]:
    results = Results()
    header = ("<!-- Generated by docs/make_results.py from {src} and benchmarks/results/; "
              "edit {src}, then run python docs/make_results.py. -->\n\n")
    out = {}
    for page in PAGES:
        src = page.replace(".md", ".in.md")
        text = (DOCS / src).read_text()
        text = header.format(src=f"docs/{src}") + render(text, results)
        out[DOCS / page] = text if page in KEEP_LINES else reflow(text)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="fail if a committed page differs")
    args = ap.parse_args(argv)
    pages = build()
    stale = [p for p, text in pages.items() if not p.exists() or p.read_text() != text]
    if args.check:
        for p in stale:
            print(f"{p.relative_to(ROOT)} is not what docs/make_results.py gives; run it",
                  file=sys.stderr)
        return 1 if stale else 0
    for p, text in pages.items():
        p.write_text(text)
        print(f"wrote {p.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
