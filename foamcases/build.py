"""Build the project's LES model library (libengineLESModels.so) for OpenFOAM v1912.

``python -m foamcases build-models [--force]``.

Two routes:

* An active OpenFOAM environment with wmake (``WM_PROJECT_DIR`` holding ``wmake/``,
  ``FOAM_SRC`` set, ``wmake`` on PATH: a user's own build or a cluster module) is used
  as it is.
* Otherwise Debian's package (binaries and libraries, no headers, no wmake): the matching
  source comes from ``apt-get source openfoam`` (a ``deb-src`` entry for the same archive is
  added when none exists), kept in ``~/.cache/engine-les/openfoam-src``; only wmake's tools
  and the lnInclude folders the library needs are built, and the library is compiled against
  the installed ``/usr/lib/lib*.so`` with the package's label size and precision.

The result is installed in a user library folder (:func:`library_file`) that generated cases
load by absolute path with ``libs ("...")`` in controlDict. A stamp beside the library holds
a hash of the sources and of the OpenFOAM installation, so a second call with nothing changed
does nothing.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import hashlib
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from .foamenv import foam_env

LIB_NAME = "libengineLESModels.so"
OPENFOAM_API = "1912"  # the API the C++ sources are written against
SOURCE_DIR = Path(__file__).resolve().parent / "lesmodels"
DEBIAN_SOLVER = "/usr/bin/pisoFoam"
# Bumped whenever the build recipe itself changes, so that old stamps are invalidated.
RECIPE_VERSION = "1"
# src/ folders whose lnInclude the library's Make/options needs (the first two are wmake's
# own PROJECT_INC).
LNINCLUDE_DIRS = (
    "OpenFOAM",
    "OSspecific/POSIX",
    "finiteVolume",
    "meshTools",
    "TurbulenceModels/turbulenceModels",
    "TurbulenceModels/incompressible",
    "transportModels/incompressible",
)
DEB_SRC_LIST = Path("/etc/apt/sources.list.d/engine-les-deb-src.list")

Log = Callable[[str], object]


class BuildError(RuntimeError):
    """A build prerequisite is missing or the build failed; the message says what to do."""


@dataclass(frozen=True)
class FoamInstall:
    """What the installed OpenFOAM reports about itself."""

    api: str  # e.g. "1912"
    patch: str  # e.g. "200626"
    label_size: int  # 32 or 64
    scalar_size: int  # 64 (DP) or 32 (SP)
    solver: str  # the pisoFoam that was asked


# ---------------------------------------------------------------------------------------------
# Locations


def _data_home() -> Path:
    return Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")


def _cache_home() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")


def cache_dir() -> Path:
    """Where the OpenFOAM source tree and the build folders are kept."""
    return _cache_home() / "engine-les"


def wmake_environment() -> dict[str, str] | None:
    """The active OpenFOAM environment with wmake, or None (then the Debian route is used)."""
    env = dict(os.environ)
    project = env.get("WM_PROJECT_DIR", "")
    if not project or not env.get("FOAM_SRC"):
        return None
    if not (Path(project) / "wmake").is_dir():
        return None
    if shutil.which("wmake", path=env.get("PATH")) is None:
        return None
    return env


def library_file() -> Path:
    """Absolute path where libengineLESModels.so is (or will be) installed.

    ``ENGINE_LES_LIBDIR`` overrides the folder. A library built in a user's own OpenFOAM
    environment goes to a folder named after its WM_OPTIONS, so it never shadows the one
    built for Debian's package.
    """
    override = os.environ.get("ENGINE_LES_LIBDIR")
    if override:
        return Path(override).expanduser().resolve() / LIB_NAME
    base = _data_home() / "engine-les"
    env = wmake_environment()
    if env is not None:
        folder = f"OpenFOAM-v{OPENFOAM_API}-{env.get('WM_OPTIONS', 'unknown')}"
    else:
        folder = f"OpenFOAM-v{OPENFOAM_API}"
    return (base / folder / "lib" / LIB_NAME).absolute()


def _stamp_file(lib: Path) -> Path:
    return lib.with_name(lib.name + ".stamp")


# ---------------------------------------------------------------------------------------------
# Small helpers


def _run(
    cmd: list[str],
    *,
    cwd: Path | None = None,
    env: dict[str, str] | None = None,
    timeout: float = 3600,
) -> subprocess.CompletedProcess[str]:
    try:
        return subprocess.run(
            cmd,
            cwd=cwd,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            timeout=timeout,
            check=False,
        )
    except FileNotFoundError as exc:
        raise BuildError(f"{cmd[0]} not found ({exc})") from exc
    except subprocess.TimeoutExpired as exc:
        raise BuildError(f"{' '.join(cmd)} timed out after {timeout:.0f} s") from exc


def _tail(text: str, n: int = 40) -> str:
    return "\n".join(text.strip().splitlines()[-n:])


def _is_root() -> bool:
    return os.geteuid() == 0


def _privileged(cmd: list[str]) -> list[str]:
    """cmd as root: directly when root, else through non-interactive sudo."""
    if _is_root():
        return cmd
    if shutil.which("sudo") is None:
        raise BuildError(f"need root for: {' '.join(cmd)} (not root, no sudo)")
    return ["sudo", "-n", *cmd]


@contextlib.contextmanager
def _lock(path: Path) -> Iterator[None]:
    """Serialise concurrent builds (e.g. parallel test sessions) on one machine."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _jobs() -> int:
    # The project's machines have 2 cores shared with other work: never more than 2 by default.
    try:
        n = int(os.environ.get("ENGINE_LES_JOBS", "0"))
    except ValueError:
        n = 0
    return n if n > 0 else 2


# ---------------------------------------------------------------------------------------------
# Inspecting the installation


_USING_RE = re.compile(r"Using:\s*OpenFOAM-\S*\s*\((\d+)\)")
_PATCH_RE = re.compile(r"patch=(\d+)")
_ARCH_RE = re.compile(r"label=(\d+);scalar=(\d+)")


def detect_openfoam(env: dict[str, str]) -> FoamInstall:
    """Ask pisoFoam for its API, patch level, label and scalar size."""
    solver = shutil.which("pisoFoam", path=env.get("PATH"))
    if solver is None and Path(DEBIAN_SOLVER).exists():
        solver = DEBIAN_SOLVER
    if solver is None:
        raise BuildError(
            "OpenFOAM is not installed: no pisoFoam on PATH. On Debian 12 install v1912 with "
            "'apt-get install openfoam', or activate an OpenFOAM v1912 environment."
        )
    out = _run([solver, "-help"], env=foam_env(env), timeout=120).stdout
    using = _USING_RE.search(out)
    arch = _ARCH_RE.search(out)
    if using is None or arch is None:
        raise BuildError(
            f"could not read the OpenFOAM version from '{solver} -help':\n{_tail(out)}"
        )
    api = using.group(1)
    if api != OPENFOAM_API:
        raise BuildError(
            f"OpenFOAM API {api} found ({solver}), but the model sources in {SOURCE_DIR} are "
            f"written for v{OPENFOAM_API}; use OpenFOAM v{OPENFOAM_API} (Debian 12's package)."
        )
    patch = _PATCH_RE.search(out)
    return FoamInstall(
        api=api,
        patch=patch.group(1) if patch else "",
        label_size=int(arch.group(1)),
        scalar_size=int(arch.group(2)),
        solver=solver,
    )


def _debian_package_versions() -> tuple[str, str]:
    """(binary version, source version) of Debian's installed openfoam package."""
    if shutil.which("dpkg-query") is None:
        raise BuildError(
            "no OpenFOAM environment with wmake is active and this is not a Debian system "
            "(no dpkg-query): activate an OpenFOAM v1912 environment (its etc/bashrc)."
        )
    res = _run(["dpkg-query", "-W", "-f=${Version}\\n${source:Version}\\n", "openfoam"])
    lines = res.stdout.split()
    if res.returncode != 0 or len(lines) < 2:
        raise BuildError(
            "no OpenFOAM environment with wmake is active and Debian's openfoam package is not "
            "installed: 'apt-get install openfoam' (v1912), or activate an OpenFOAM v1912 "
            "environment with wmake."
        )
    return lines[0], lines[1]


def _foam_libdir(solver: str) -> Path:
    """Folder of the libOpenFOAM.so that the solver links (Debian: /usr/lib)."""
    res = _run(["ldd", solver], env=foam_env(debian=True))
    match = re.search(r"libOpenFOAM\.so\s*=>\s*(\S+)", res.stdout)
    if match is None:
        raise BuildError(f"could not locate libOpenFOAM.so of {solver}:\n{_tail(res.stdout)}")
    return Path(os.path.realpath(match.group(1))).parent


def _wm_arch() -> str:
    machine = platform.machine()
    arch = {"x86_64": "linux64", "aarch64": "linuxARM64", "ppc64le": "linuxPPC64le"}.get(machine)
    if arch is None:
        raise BuildError(f"unsupported machine type {machine} for the Debian build route")
    return arch


# ---------------------------------------------------------------------------------------------
# The Debian route: source tree, wmake tools, lnInclude folders


def _apt_archive_of_openfoam() -> tuple[str, str, str]:
    """(URI, suite, component) of the archive the installed openfoam package comes from."""
    out = _run(["apt-cache", "policy", "openfoam"]).stdout
    lines = out.splitlines()
    for i, line in enumerate(lines):
        if line.strip().startswith("***"):
            for follow in lines[i + 1 :]:
                parts = follow.split()
                if len(parts) >= 3 and parts[1].startswith(("http", "https", "ftp", "file")):
                    suite, _, comp = parts[2].partition("/")
                    return parts[1].rstrip("/"), suite, comp or "main"
                if len(parts) >= 2 and not parts[0].isdigit():
                    break  # the next version's block
    raise BuildError(
        "cannot tell which Debian archive the installed openfoam comes from "
        f"('apt-cache policy openfoam'):\n{_tail(out)}"
    )


def _apt_source_entries() -> list[tuple[str, set[str], set[str], str]]:
    """(type, URIs, suites, signed-by) for every APT source entry (one-line and deb822)."""
    entries: list[tuple[str, set[str], set[str], str]] = []
    root = Path("/etc/apt")
    files = [root / "sources.list", *sorted((root / "sources.list.d").glob("*"))]
    for path in files:
        if not path.is_file():
            continue
        try:
            text = path.read_text(errors="replace")
        except OSError:
            continue
        if path.suffix == ".sources":
            for stanza in re.split(r"\n\s*\n", text):
                fields: dict[str, str] = {}
                for raw in stanza.splitlines():
                    if raw.startswith("#") or ":" not in raw or raw[:1].isspace():
                        continue
                    key, _, value = raw.partition(":")
                    fields[key.strip().lower()] = value.strip()
                if fields.get("enabled", "yes").lower() == "no":
                    continue
                uris = {u.rstrip("/") for u in fields.get("uris", "").split()}
                suites = set(fields.get("suites", "").split())
                for typ in fields.get("types", "").split():
                    entries.append((typ, uris, suites, fields.get("signed-by", "")))
        elif path.suffix == ".list" or path.name == "sources.list":
            for raw in text.splitlines():
                line = raw.split("#", 1)[0].strip()
                m = re.match(r"(deb|deb-src)\s+(?:\[([^\]]*)\]\s+)?(\S+)\s+(\S+)", line)
                if m:
                    opts = dict(
                        o.split("=", 1) for o in (m.group(2) or "").split() if "=" in o
                    )
                    uri = m.group(3).rstrip("/")
                    entries.append((m.group(1), {uri}, {m.group(4)}, opts.get("signed-by", "")))
    return entries


def _ensure_deb_src(log: Log) -> None:
    """Add a deb-src entry for openfoam's archive when there is none, then apt-get update."""
    uri, suite, comp = _apt_archive_of_openfoam()
    entries = _apt_source_entries()
    if any(t == "deb-src" and uri in u and suite in s for t, u, s, _ in entries):
        # The entry exists; its index may never have been fetched.
        _apt_update(log)
        return
    signed_by = next((sb for t, u, s, sb in entries if t == "deb" and uri in u and sb), "")
    opts = f"[signed-by={signed_by}] " if signed_by else ""
    line = f"deb-src {opts}{uri} {suite} {comp}\n"
    log(f"adding APT source entry {DEB_SRC_LIST}: {line.strip()}")
    hint = (
        f"add it by hand (as root): echo '{line.strip()}' > {DEB_SRC_LIST} && apt-get update"
    )
    if _is_root():
        DEB_SRC_LIST.write_text(
            "# Added by engine-les (python -m foamcases build-models) for apt-get source openfoam\n"
            + line
        )
    else:
        try:
            res = subprocess.run(
                _privileged(["tee", str(DEB_SRC_LIST)]),
                input=line,
                text=True,
                capture_output=True,
                check=False,
            )
        except BuildError as exc:
            raise BuildError(f"the OpenFOAM sources need a deb-src entry; {hint}") from exc
        if res.returncode != 0:
            raise BuildError(f"the OpenFOAM sources need a deb-src entry; {hint}")
    _apt_update(log)


def _apt_update(log: Log) -> None:
    log("apt-get update")
    res = _run(_privileged(["apt-get", "update"]), timeout=1800)
    if res.returncode != 0:
        raise BuildError(f"apt-get update failed:\n{_tail(res.stdout)}")


def _fetch_source(dest: Path, source_version: str, log: Log) -> None:
    """apt-get source openfoam=<version> unpacked into dest."""
    if shutil.which("apt-get") is None:
        raise BuildError("apt-get not found: the Debian route needs APT (or an OpenFOAM env)")
    if shutil.which("dpkg-source") is None:
        raise BuildError("dpkg-source not found: 'apt-get install dpkg-dev' (for apt-get source)")
    work = dest.parent / f".download-{os.getpid()}"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    try:
        cmd = ["apt-get", "source", "-q", f"openfoam={source_version}"]
        log(f"{' '.join(cmd)} (in {work})")
        res = _run(cmd, cwd=work, timeout=3600)
        if res.returncode != 0:
            # The usual cause is no deb-src entry (or an index never fetched): add it, retry.
            _ensure_deb_src(log)
            res = _run(cmd, cwd=work, timeout=3600)
        if res.returncode != 0:
            # The archive may have moved on to another Debian revision of the same upstream
            # release; that source fits the installed libraries as well.
            unpinned = ["apt-get", "source", "-q", "openfoam"]
            log(f"{' '.join(cmd)} failed; trying {' '.join(unpinned)}")
            retry = _run(unpinned, cwd=work, timeout=3600)
            if retry.returncode != 0:
                raise BuildError(f"'{' '.join(cmd)}' failed:\n{_tail(res.stdout)}")
        trees = [p for p in work.iterdir() if p.is_dir() and (p / "wmake").is_dir()]
        if len(trees) != 1:
            raise BuildError(f"apt-get source gave no OpenFOAM tree in {work}")
        upstream = source_version.split(":")[-1].rsplit("-", 1)[0]
        if trees[0].name != f"openfoam-{upstream}":
            raise BuildError(
                f"apt-get source gave {trees[0].name}, but the installed package is "
                f"openfoam {source_version}: the sources would not match the libraries"
            )
        shutil.rmtree(dest, ignore_errors=True)
        trees[0].rename(dest)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def ensure_source_tree(source_version: str, log: Log) -> Path:
    """The unpacked (and Debian-patched) OpenFOAM source, fetched once and kept in the cache."""
    root = cache_dir() / "openfoam-src"
    tree = root / f"openfoam-{source_version}"
    marker = tree / ".engine-les-unpacked"
    if marker.is_file() and marker.read_text().strip() == source_version:
        return tree
    root.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    _fetch_source(tree, source_version, log)
    marker.write_text(source_version + "\n")
    log(f"OpenFOAM {source_version} source in {tree} ({time.monotonic() - t0:.1f} s)")
    return tree


def _debian_build_env(tree: Path, foam: FoamInstall, stage: Path) -> dict[str, str]:
    """The WM_* environment wmake expects, matching Debian's debian/rules."""
    arch = _wm_arch()
    precision = {64: "DP", 32: "SP"}[foam.scalar_size]
    label_opt = f"Int{foam.label_size}"
    env = {k: v for k, v in os.environ.items() if not k.startswith(("WM_", "FOAM_"))}
    env.update(
        WM_PROJECT="OpenFOAM",
        WM_PROJECT_VERSION=f"v{foam.api}",
        WM_PROJECT_DIR=str(tree),
        WM_DIR=str(tree / "wmake"),
        WM_ARCH=arch,
        WM_ARCH_OPTION="64",
        WM_OSTYPE="POSIX",
        WM_COMPILER="Gcc",
        WM_COMPILER_TYPE="system",
        WM_COMPILER_LIB_ARCH="64",
        WM_PRECISION_OPTION=precision,
        WM_LABEL_SIZE=str(foam.label_size),
        WM_LABEL_OPTION=label_opt,
        WM_COMPILE_OPTION="Opt",
        WM_OPTIONS=f"{arch}Gcc{precision}{label_opt}Opt",
        WM_MPLIB="SYSTEMOPENMPI",
        WM_NCOMPPROCS=str(_jobs()),
        FOAM_SRC=str(tree / "src"),
        FOAM_LIBBIN=str(_foam_libdir(foam.solver)),
        FOAM_USER_LIBBIN=str(stage),
        PATH=f"{tree / 'wmake'}:{os.environ.get('PATH', '/usr/bin:/bin')}",
        # Debian's patched rules append dpkg-buildflags; dropping -g only shrinks the .so.
        DEB_CXXFLAGS_STRIP="-g",
        DEB_CFLAGS_STRIP="-g",
    )
    return env


def _prepare_debian_tree(tree: Path, env: dict[str, str], log: Log) -> None:
    """Build wmake's own tools and the lnInclude folders, once per source tree."""
    for tool in ("g++", "make"):
        if shutil.which(tool) is None:
            raise BuildError(f"{tool} not found: 'apt-get install g++ make'")
    tools = tree / "platforms" / "tools" / f"{env['WM_ARCH']}Gcc" / "wmkdepend"
    if not tools.exists():
        log("building wmake tools (wmake/src)")
        res = _run(["make", "-C", str(tree / "wmake" / "src"), "all"], env=env)
        if res.returncode != 0 or not tools.exists():
            raise BuildError(f"building wmake's tools failed:\n{_tail(res.stdout)}")
    marker = tree / ".engine-les-lninclude"
    wanted = "\n".join(LNINCLUDE_DIRS)
    if marker.is_file() and marker.read_text() == wanted:
        return
    log("making lnInclude folders: " + ", ".join(LNINCLUDE_DIRS))
    for sub in LNINCLUDE_DIRS:
        res = _run(["wmakeLnInclude", "-u", str(tree / "src" / sub)], env=env)
        if res.returncode != 0:
            raise BuildError(f"wmakeLnInclude {sub} failed:\n{_tail(res.stdout)}")
    marker.write_text(wanted)


# ---------------------------------------------------------------------------------------------
# Cache key, build, install


def _source_files() -> list[Path]:
    skip_dirs = {"lnInclude", "__pycache__"}
    files = []
    for path in sorted(SOURCE_DIR.rglob("*")):
        rel = path.relative_to(SOURCE_DIR)
        if not path.is_file() or skip_dirs & set(rel.parts) or path.suffix == ".md":
            continue  # documentation does not change the library
        # wmake's own output folders Make/<WM_OPTIONS>/ would change on every build
        if rel.parts[0] == "Make" and len(rel.parts) > 2:
            continue
        files.append(path)
    return files


def cache_key(foam: FoamInstall, route: str, route_id: str) -> str:
    """Hash of the sources, the OpenFOAM installation and the build route."""
    h = hashlib.sha256()
    h.update(f"recipe={RECIPE_VERSION}\n".encode())
    h.update(f"api={foam.api} patch={foam.patch} label={foam.label_size} ".encode())
    h.update(f"scalar={foam.scalar_size} route={route} id={route_id}\n".encode())
    for path in _source_files():
        h.update(str(path.relative_to(SOURCE_DIR)).encode() + b"\0")
        h.update(path.read_bytes() + b"\0")
    return h.hexdigest()


def _read_stamp(lib: Path) -> dict[str, str]:
    try:
        data = json.loads(_stamp_file(lib).read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def build_models(force: bool = False, log: Log = print) -> Path:
    """Compile libengineLESModels.so if needed; returns the installed library's path.

    Raises BuildError with a message saying what to do when a prerequisite is missing.
    """
    if not (SOURCE_DIR / "Make" / "files").is_file():
        raise BuildError(f"model sources not found in {SOURCE_DIR}")
    env = wmake_environment()
    if env is not None:
        route = "wmake-env"
        foam = detect_openfoam(env)
        route_id = f"{env['WM_PROJECT_DIR']}:{env.get('WM_OPTIONS', '')}"
        source_version = ""
    else:
        route = "debian"
        foam = detect_openfoam(foam_env(debian=True))
        binary_version, source_version = _debian_package_versions()
        route_id = binary_version
    target = library_file()
    key = cache_key(foam, route, route_id)
    if not force and target.is_file() and _read_stamp(target).get("key") == key:
        log(f"{LIB_NAME} is up to date ({target}); nothing to do")
        return target

    with _lock(cache_dir() / "build.lock"):
        # Another process may have finished the same build while we waited.
        if not force and target.is_file() and _read_stamp(target).get("key") == key:
            log(f"{LIB_NAME} is up to date ({target}); nothing to do")
            return target
        t0 = time.monotonic()
        build_dir = cache_dir() / "build" / key[:16]
        stage = build_dir / "lib"
        if route == "debian":
            tree = ensure_source_tree(source_version, log)
            build_env = _debian_build_env(tree, foam, stage)
            _prepare_debian_tree(tree, build_env, log)
        else:
            assert env is not None
            build_env = dict(env)
        build_env["ENGINE_LES_LIBBIN"] = str(stage)
        build_env["WM_NCOMPPROCS"] = str(_jobs())

        # Build in a copy so that the package data never holds wmake's object files.
        shutil.rmtree(build_dir, ignore_errors=True)
        shutil.copytree(SOURCE_DIR, build_dir, ignore=shutil.ignore_patterns("lnInclude"))
        log(f"compiling {LIB_NAME} with wmake ({route}, in {build_dir})")
        res = _run(["wmake", f"-j{_jobs()}", "libso"], cwd=build_dir, env=build_env)
        (build_dir / "log.wmake").write_text(res.stdout)
        built = stage / LIB_NAME
        if res.returncode != 0 or not built.is_file():
            raise BuildError(
                f"wmake failed (full log: {build_dir / 'log.wmake'}):\n{_tail(res.stdout)}"
            )

        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name(target.name + f".tmp{os.getpid()}")
        shutil.copy2(built, tmp)
        os.replace(tmp, target)  # atomic: a running solver never sees half a file
        stamp = {
            "key": key,
            "route": route,
            "openfoam": f"v{foam.api} patch {foam.patch} label={foam.label_size} "
            f"scalar={foam.scalar_size}",
            "route_id": route_id,
            "built": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
        _stamp_file(target).write_text(json.dumps(stamp, indent=1) + "\n")
        shutil.rmtree(build_dir, ignore_errors=True)
        log(f"built {LIB_NAME} in {time.monotonic() - t0:.1f} s; installed {target}")
        return target


def main(argv: list[str] | None = None) -> int:
    """``python -m foamcases build-models [--force] [--print-path]``."""
    args_in = list(sys.argv[1:] if argv is None else argv)
    if args_in[:1] == ["build-models"]:
        args_in = args_in[1:]
    parser = argparse.ArgumentParser(
        prog="python -m foamcases build-models",
        description="Compile the project's LES models (libengineLESModels.so) against the "
        "installed OpenFOAM v1912 and install them in a user library folder.",
    )
    parser.add_argument("--force", action="store_true", help="rebuild even if up to date")
    parser.add_argument(
        "--print-path", action="store_true", help="print where the library is installed and exit"
    )
    args = parser.parse_args(args_in)
    if args.print_path:
        print(library_file())
        return 0
    try:
        build_models(force=args.force)
    except BuildError as exc:
        print(f"build-models: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
