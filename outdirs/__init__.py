"""Directories a command creates or replaces: the rules every tool of the project shares.

A command writes its results into one directory of its own. It may replace a directory only
when that directory carries the command's own marker (so it is something the command made),
and never a directory that holds something more valuable:

- ``/``, the user's home, the current directory or any of its parents;
- a directory with a ``.git`` anywhere below it (a checkout);
- a directory with a foamcases ``case.json`` below it (below, not in it: a case's own
  case.json is its marker).

Replacing goes through a temporary sibling and a rename, so that a failure part-way leaves the
old directory whole: the new content is written into ``.NAME.new-PID``, the old directory is
renamed aside to ``.NAME.old-PID``, the new one is renamed into place, and only then is the
old one deleted.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

__all__ = ["OutDirError", "TOOLS", "made_by", "check_target", "check_replaceable", "replacing",
           "fresh_dir"]

# The marker file of each tool's directory.
CASE_MARKER = "case.json"  # foamcases: the case's parameters
REPORT_MARKER = ".analysis-report"  # analysis: written first into every report directory
STUDY_MARKER = "study_run.json"  # study: a run's committed results
RUN_MARKER = "summary.json"  # hrsph_ref: the run summary, with "tool": "hrsph_ref"
JOB_MARKER = "job.json"  # hrsph_ref job: the job's command and estimate
JOB_TOOL = "hrsph_ref job"  # the tool key of a job directory, and its marker's "tool"


class OutDirError(ValueError):
    """A directory a command was asked to write or replace and must not."""


def _json_key(path: Path, key: str) -> object:
    try:
        return json.loads(path.read_text()).get(key)
    except (OSError, ValueError, AttributeError):
        return None


def _is_case(d: Path) -> bool:
    return _json_key(d / CASE_MARKER, "foamcases_version") is not None


def _is_report(d: Path) -> bool:
    return (d / REPORT_MARKER).is_file()


def _is_study_run(d: Path) -> bool:
    return (d / STUDY_MARKER).is_file()


def _is_hrsph_run(d: Path) -> bool:
    try:
        s = json.loads((d / RUN_MARKER).read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(s, dict):
        return False
    if "tool" in s:
        return s["tool"] == "hrsph_ref"
    # A summary without the key (hrsph_ref wrote none before it had one): a case's name, a
    # status, and the parameters by group, the case's and the particle solver's or the
    # spectral reference's.
    p = s.get("parameters")
    return (isinstance(s.get("case"), str) and isinstance(s.get("status"), str)
            and isinstance(p, dict) and isinstance(p.get("case"), dict)
            and (isinstance(p.get("solver"), dict) or isinstance(p.get("reference"), dict)))


def _is_hrsph_job(d: Path) -> bool:
    return _json_key(d / JOB_MARKER, "tool") == JOB_TOOL


# Tool name -> (what its directory is called, the test that a directory is one).
TOOLS: dict[str, tuple[str, Callable[[Path], bool]]] = {
    "foamcases": ("a foamcases case", _is_case),
    "analysis": ("an analysis report", _is_report),
    "study": ("a study run's results", _is_study_run),
    "hrsph_ref": ("an hrsph_ref run", _is_hrsph_run),
    JOB_TOOL: ("an hrsph_ref job directory", _is_hrsph_job),
}


def made_by(d: Path) -> str | None:
    """The tool whose marker the directory carries (a study run is also a report: study
    wins), or None."""
    d = Path(d)
    for tool in ("study", "foamcases", "analysis", "hrsph_ref", JOB_TOOL):
        if TOOLS[tool][1](d):
            return tool
    return None


def _below(d: Path, name: str, skip_top: bool) -> Path | None:
    """The first path called name anywhere below d (d's own entry too unless skip_top)."""
    for root, dirs, files in os.walk(d):
        here = Path(root)
        if (name in files or name in dirs) and not (skip_top and here == d):
            return here / name
        if ".git" in dirs and name != ".git":
            dirs.remove(".git")
    return None


def check_target(path: Path | str, what: str) -> Path:
    """Refuse a directory path no command may write into or replace; return it resolved.

    what names the option that gave the path (for example "--out"), for the message."""
    if str(path).strip() == "":
        raise OutDirError(f"{what} is empty: give a directory")
    p = Path(path).expanduser().resolve()
    cwd = Path.cwd().resolve()
    if p == Path(p.anchor):
        raise OutDirError(f"{what} {path} is the file-system root")
    if p == Path.home().resolve():
        raise OutDirError(f"{what} {path} is the home directory")
    if p == cwd or p in cwd.parents:
        raise OutDirError(f"{what} {path} is the current directory or one of its parents")
    for parent in (p, *p.parents):
        if parent.exists() and not parent.is_dir():
            kind = "is a file" if parent == p else f"lies under the file {parent}"
            raise OutDirError(f"{what} {path} {kind}: give a directory")
    return p


def _refuse_contents(p: Path, what: str, tool: str) -> None:
    git = _below(p, ".git", skip_top=False)
    if git is not None:
        raise OutDirError(f"{what} {p} holds a git checkout ({git}): never replaced")
    case = _below(p, CASE_MARKER, skip_top=True)
    if case is not None:
        raise OutDirError(f"{what} {p} holds a foamcases case ({case}): never replaced")
    owner = made_by(p)
    if owner != tool:
        desc = TOOLS[tool][0]
        if owner is None:
            raise OutDirError(f"{what} {p} exists and is not {desc} (no {_marker_name(tool)} "
                              "in it): refused, since --force replaces only what this command "
                              "made; choose another directory or remove it yourself")
        raise OutDirError(f"{what} {p} is {TOOLS[owner][0]}, not {desc}: refused")


def _marker_name(tool: str) -> str:
    return {"foamcases": CASE_MARKER, "analysis": REPORT_MARKER, "study": STUDY_MARKER,
            "hrsph_ref": f"{RUN_MARKER} naming hrsph_ref",
            JOB_TOOL: f"{JOB_MARKER} written by `hrsph_ref job`"}[tool]


def _nonempty(p: Path) -> bool:
    return p.is_dir() and any(p.iterdir())


def check_replaceable(path: Path | str, what: str, tool: str, force: bool) -> Path:
    """check_target, and for an existing non-empty directory: refused without force, and
    with force unless it is this tool's own. Returns the resolved path."""
    p = check_target(path, what)
    if _nonempty(p):
        if not force:
            raise OutDirError(f"{what} {path} exists and is not empty: choose another "
                              "directory, or pass --force to replace it")
        _refuse_contents(p, what, tool)
    return p


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _finish_stopped_swaps(p: Path) -> None:
    """Complete what an earlier replacement stopped between its steps (its process is gone):
    a finished new copy waiting beside a renamed-away old one takes the old one's place; an
    old copy whose replacement is in place, or a new copy never finished, is removed; an old
    copy with nothing in its place is put back."""
    if not p.parent.is_dir():
        return
    me = os.getpid()  # called before this process makes its own: any of its pid is stale
    for side in sorted(p.parent.glob(f".{p.name}.old-*")) + \
            sorted(p.parent.glob(f".{p.name}.new-*")):
        kind, _, pid = side.name.rpartition("-")
        if not pid.isdigit() or (int(pid) != me and _alive(int(pid))):
            continue
        new = p.with_name(f".{p.name}.new-{pid}")
        if kind.endswith(".old"):
            if not p.exists() and new.is_dir():
                os.replace(new, p)  # the body had finished: the swap's second rename
                print(f"outdirs: finished replacing {p} (a run stopped between renames)",
                      file=sys.stderr)
            elif not p.exists():
                os.replace(side, p)
                print(f"outdirs: {p} put back from {side.name}", file=sys.stderr)
                continue
            shutil.rmtree(side, ignore_errors=True)
        elif side.exists():
            shutil.rmtree(side, ignore_errors=True)


@contextlib.contextmanager
def replacing(path: Path | str, what: str, tool: str, force: bool) -> Iterator[Path]:
    """Yield an empty temporary sibling of path to write the new content into. When the body
    ends without an exception the sibling takes path's place (the old directory, checked by
    check_replaceable, is deleted only after); otherwise the sibling is removed and path is
    left as it was. A replacement an earlier process left half-done is completed first."""
    _finish_stopped_swaps(check_target(path, what))
    p = check_replaceable(path, what, tool, force)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.name}.new-{os.getpid()}")
    old = p.with_name(f".{p.name}.old-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if p.exists():
        os.replace(p, old)
    os.replace(tmp, p)
    shutil.rmtree(old, ignore_errors=True)


def fresh_dir(path: Path | str, what: str, tool: str, force: bool) -> Path:
    """An empty directory at path for a command that writes into it as it goes (a long run):
    an existing one is checked by check_replaceable and swapped out by renames first."""
    with replacing(path, what, tool, force):
        pass
    return Path(path).expanduser().resolve()
