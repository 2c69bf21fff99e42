"""Figures of a run (matplotlib, no display needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import operators as op  # noqa: E402


def max_velocity(path: Path, cols: dict[str, np.ndarray], title: str) -> None:
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.plot(cols["t"], cols["u_exact"], "k-", label="exact $U e^{bt}$")
    a.plot(cols["t"], cols["u_max"], "r--", label="hrSPH $u_{max}$")
    a.set_xlabel("t")
    a.set_ylabel("max |u|")
    a.legend()
    b.plot(cols["t"], 100 * cols["linf"], "r-")
    b.set_xlabel("t")
    b.set_ylabel(r"$L_\infty$ error of $u_{max}$ (%)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def vorticity_2d(path: Path, u_mesh: np.ndarray, h: float, title: str) -> None:
    w = op.vorticity(u_mesh, h)
    fig, ax = plt.subplots(figsize=(5, 4.3))
    n = w.shape[0]
    im = ax.imshow(w.T, origin="lower", extent=(0, n * h, 0, n * h), cmap="RdBu_r")
    fig.colorbar(im, ax=ax, label=r"$\omega$")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def energy_3d(path: Path, e: dict[str, np.ndarray], nu: float, title: str) -> None:
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.plot(e["t"], e["E_k"], "b-")
    a.set_xlabel("t")
    a.set_ylabel("$E_k$")
    b.plot(e["t"], e["dissipation"], "b-", label=r"$-dE_k/dt$")
    b.plot(e["t"], 2 * nu * e["enstrophy"], "r--", label=r"$2\nu\,\zeta$")
    b.set_xlabel("t")
    b.set_ylabel("dissipation rate")
    b.legend()
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
