"""Build docs/convergence.md from docs/convergence.in.md and the committed coarse mesh ladder.

    python docs/make_convergence.py [--check]

The placeholder @{ladder} becomes the tables of `python -m analysis convergence` on
study/runs/coarse/ (ladder_n7, ladder_n10, open100_LDOEM, ladder_n20) for the measures of
SHOWN. --check fails if the committed page differs from what the runs give (a test runs it).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from analysis.convergence_report import analyse, load_level, markdown

DOCS = Path(__file__).resolve().parent
RUNS = DOCS.parent / "study" / "runs" / "coarse"
LADDER = ("ladder_n7", "ladder_n10", "open100_LDOEM", "ladder_n20")
SHOWN = ["swirl_number.z1", "swirl_number.z3", "swirl_number.z6", "F_zz_norm.z1",
         "F_theta_z_norm.z1", "F_theta_z_norm.z6", "lamb_oseen.z1.Omega", "lamb_oseen.z1.c",
         "lamb_oseen.z3.c", "centre_slope.z1", "Vz_axis_over_max.z1", "Vz_axis_over_max.z3",
         "Vz_axis_over_max.z5", "separation_length_over_R"]


def build() -> str:
    res = analyse([load_level(RUNS / n) for n in LADDER])
    tables = markdown(res, SHOWN).split("\n", 2)[2]  # without the page title
    tables = tables.replace("\n## ", "\n### ")
    return (DOCS / "convergence.in.md").read_text().replace("@{ladder}", tables.strip())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--check", action="store_true", help="compare with the committed page")
    a = p.parse_args(argv)
    text = build()
    page = DOCS / "convergence.md"
    if a.check:
        if not page.exists() or page.read_text() != text:
            print(f"{page} is not what the runs give: run python docs/make_convergence.py",
                  file=sys.stderr)
            return 1
        return 0
    page.write_text(text)
    print(f"wrote {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
