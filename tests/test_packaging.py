"""The project installs on its own: declared dependencies, the lock, the wheel.

A new machine has a fresh clone and nothing beside it, so nothing may read a
folder outside the checkout; every third-party import is declared in
pyproject.toml and every package of the install is pinned in requirements.lock;
the wheel carries the migrations, the seeds and the reference tables with their
licences, and a wheel install migrates, seeds and analyses from any directory.
"""

from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from collections.abc import Iterator
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

from catalog.resources import package_folder, parroblib_dir, serroblib_dir
from catalog.store.database import head_revision, migrations_dir, seeds_dir

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
#: folders of a checkout that are not the project's sources
NOT_SOURCES = {"build", "dist", "venv", "node_modules", "__pycache__"}
#: folders of the project whose imports must be runtime dependencies
RUNTIME = ("catalog", "service", "migrations")
#: folders of the project whose imports may be development dependencies too
DEVELOPMENT = ("tests", "bench")
#: dependencies that no module imports but a dependency needs for what the project calls
INDIRECT = {
    "scipy": "networkx.graph_edit_distance (catalog.isomorphism.similarity) imports it",
    "httptools": "manipcat serve's uvicorn parses HTTP with it when installed (http='auto')",
    "uvloop": "manipcat serve's uvicorn runs its event loop on it when installed (loop='auto')",
}


def project_files(pattern: str) -> Iterator[Path]:
    """The project's files matching ``pattern``, outside hidden, build and cache folders."""
    for path in sorted(ROOT.glob(pattern)):
        parts = path.relative_to(ROOT).parts
        if any(p.startswith(".") or p in NOT_SOURCES or p.endswith(".egg-info") for p in parts):
            continue
        yield path


def requirement_names(specs: list[str]) -> set[str]:
    return {canonicalize_name(Requirement(spec).name) for spec in specs}


def runtime_requirements() -> list[str]:
    return list(PYPROJECT["project"]["dependencies"])


def dev_requirements() -> list[str]:
    return list(PYPROJECT["project"]["optional-dependencies"]["dev"])


def feature_requirements() -> list[str]:
    """The optional extras a user installs for a feature (``dask``), not ``dev``."""
    extras = PYPROJECT["project"]["optional-dependencies"]
    return [spec for name, specs in extras.items() if name != "dev" for spec in specs]


def guarded_imports(folders: tuple[str, ...], modules: set[str]) -> dict[str, set[str]]:
    """Each import of ``modules`` in ``folders`` that is not inside a function, under
    a ``try`` that catches ``ImportError``: the places where an optional extra's
    package would be needed at import time. Empty when every one is lazy and guarded."""
    loose: dict[str, set[str]] = {}
    for folder in folders:
        for path in project_files(f"{folder}/**/*.py"):
            tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
            guarded: set[int] = set()
            for function in ast.walk(tree):
                if not isinstance(function, ast.FunctionDef | ast.AsyncFunctionDef):
                    continue
                for node in ast.walk(function):
                    catches = isinstance(node, ast.Try) and any(
                        isinstance(h.type, ast.Name) and h.type.id == "ImportError"
                        for h in node.handlers
                    )
                    if catches:
                        guarded |= {id(n) for stmt in node.body for n in ast.walk(stmt)}
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    top = name.partition(".")[0]
                    if top in modules and id(node) not in guarded:
                        loose.setdefault(top, set()).add(str(path.relative_to(ROOT)))
    return loose


def lock() -> dict[str, str]:
    pins = {}
    for number, line in enumerate((ROOT / "requirements.lock").read_text().splitlines(), 1):
        match = re.fullmatch(r"([A-Za-z0-9][A-Za-z0-9._-]*)==(\S+)", line)
        assert match, f"requirements.lock:{number}: not a pin name==version: {line!r}"
        pins[canonicalize_name(match[1])] = match[2]
    return pins


# --- nothing outside the checkout ----------------------------------------------------

#: the folder beside a developer's checkout that a user's clone does not have
SIBLING_NAME = "shared"
#: a path to it: ``../<name>``, ``<path> / "<name>"``, ``os.path.join(..., "<name>")``
SIBLING = re.compile(
    rf"""\.\./{SIBLING_NAME}\b|/\s*["']{SIBLING_NAME}["']|join\([^)]*["']{SIBLING_NAME}["']"""
)


def test_no_module_reads_a_folder_beside_the_checkout():
    found = [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
        for path in project_files("**/*.py")
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if SIBLING.search(line)
    ]
    assert found == []


def test_the_pattern_finds_the_ways_of_writing_that_path():
    name = SIBLING_NAME
    written = [
        f'DATA = Path(__file__).resolve().parents[2] / "{name}" / "data"',
        f"SERROBLIB = ROOT.parent / '{name}' / 'data'",
        f'open("../{name}/data/serroblib/README.md")',
        f'os.path.join(here, "..", "{name}")',
    ]
    assert [line for line in written if not SIBLING.search(line)] == []
    assert not SIBLING.search(f"{name} = {{frozenset(c) for c in found}}")
    assert not SIBLING.search(f'"""{name} by the CLI and the service"""')


# --- the reference tables --------------------------------------------------------------


def test_the_reference_tables_are_inside_the_package():
    package = ROOT / "catalog"
    assert serroblib_dir() == package / "data" / "serroblib"
    assert parroblib_dir() == package / "data" / "parroblib"
    assert sorted(p.name for p in serroblib_dir().glob("mdl_*dof")) == [
        f"mdl_{n}dof" for n in range(1, 8)
    ]
    tables = [p.relative_to(serroblib_dir()).as_posix() for p in serroblib_dir().rglob("*.csv")]
    assert len(tables) == 96
    named = [re.fullmatch(r"mdl_(\d)dof/S\1([PR]+)\.csv", t) for t in tables]
    assert [t for t, m in zip(tables, named, strict=True) if not m or len(m[2]) != int(m[1])] == []
    assert sorted(p.name for p in parroblib_dir().glob("sym_*")) == [
        "sym_2T0R",
        "sym_2T1R",
        "sym_3T0R",
        "sym_3T1R",
        "sym_3T2R",
        "sym_3T3R",
    ]


@pytest.mark.parametrize("folder", [serroblib_dir, parroblib_dir])
def test_each_reference_table_keeps_its_licence_and_origin(folder):
    licence = (folder() / "LICENSE.txt").read_text(encoding="utf-8")
    assert licence.startswith("MIT License\n")
    assert "Copyright (c) 2020 Moritz Schappler, Leibniz Universität Hannover" in licence
    assert "The above copyright notice and this permission notice shall be included" in licence
    readme = (folder() / "README.md").read_text(encoding="utf-8")
    assert re.search(r"SchapplM/robsynth-(ser|par)roblib`, commit [0-9a-f]{40}", readme)


def test_a_missing_package_folder_is_named():
    with pytest.raises(FileNotFoundError, match=r"'data/nothing-here'.*reinstall manipcat"):
        package_folder("data/nothing-here")


def test_a_checkout_finds_migrations_and_seeds_at_its_top():
    assert migrations_dir() == ROOT / "migrations"
    assert seeds_dir() == ROOT / "seeds"


# --- dependencies and the lock --------------------------------------------------------


def third_party_imports(folders: tuple[str, ...]) -> dict[str, set[str]]:
    """Top-level names of the modules imported in ``folders`` that are neither the
    standard library's nor the project's, each with the files importing it."""
    local = {"catalog", "service"} | {p.stem for f in DEVELOPMENT for p in (ROOT / f).glob("*.py")}
    found: dict[str, set[str]] = {}
    for folder in folders:
        for path in project_files(f"{folder}/**/*.py"):
            tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    top = name.partition(".")[0]
                    if top not in sys.stdlib_module_names and top not in local:
                        found.setdefault(top, set()).add(str(path.relative_to(ROOT)))
    return found


def distributions_of(modules: dict[str, set[str]]) -> dict[str, set[str]]:
    """The installed distributions providing each module (by canonical name)."""
    providers = metadata.packages_distributions()
    return {m: {canonicalize_name(d) for d in providers.get(m, [])} for m in modules}


def test_every_runtime_import_is_a_runtime_dependency():
    """Or a feature's extra (``manipcat[dask]``), imported only where the feature is
    used and named when it is missing."""
    imports = third_party_imports(RUNTIME)
    assert {"numpy", "networkx", "sqlalchemy", "alembic", "fastapi", "rich"} <= set(imports)
    declared = requirement_names(runtime_requirements())
    features = requirement_names(feature_requirements())
    assert "distributed" in features
    providers = distributions_of(imports)
    undeclared = {
        module: sorted(imports[module])
        for module, dists in providers.items()
        if not dists & (declared | features)
    }
    assert undeclared == {}
    optional = {module for module, dists in providers.items() if not dists & declared}
    assert optional == {"distributed"}
    assert guarded_imports(RUNTIME, optional) == {}


def test_every_test_and_bench_import_is_a_dependency():
    imports = third_party_imports(DEVELOPMENT)
    assert {"pytest", "hypothesis", "httpx", "playwright"} <= set(imports)
    declared = requirement_names(runtime_requirements() + dev_requirements())
    undeclared = {
        module: sorted(imports[module])
        for module, dists in distributions_of(imports).items()
        if not dists & declared
    }
    assert undeclared == {}


@pytest.mark.parametrize(("name", "why"), sorted(INDIRECT.items()))
def test_what_a_dependency_needs_for_the_project_is_declared(name, why):
    assert name in requirement_names(runtime_requirements()), why


def closure(specs: list[str]) -> set[str]:
    """The canonical names of ``specs`` and of everything they require, as installed."""
    seen: set[str] = set()
    todo = [(Requirement(spec), {""}) for spec in specs]
    while todo:
        requirement, extras = todo.pop()
        if requirement.marker is not None and not any(
            requirement.marker.evaluate({"extra": e}) for e in extras
        ):
            continue
        name = canonicalize_name(requirement.name)
        wanted = {""} | set(requirement.extras)
        key = f"{name}[{','.join(sorted(wanted))}]"
        if key in seen:
            continue
        seen.add(key)
        try:
            needs = metadata.distribution(name).requires or []
        except metadata.PackageNotFoundError:
            pytest.fail(f"{name} is not installed: pip install -c requirements.lock -e '.[dev]'")
        todo.extend((Requirement(need), wanted) for need in needs)
    return {key.partition("[")[0] for key in seen}


def test_the_lock_pins_exactly_the_packages_of_the_development_install():
    needed = closure(runtime_requirements() + dev_requirements())
    assert {"scipy", "schemathesis", "setuptools", "pytest"} <= needed
    pinned = set(lock())
    assert sorted(needed - pinned) == [], "needed but not pinned"
    assert sorted(pinned - needed) == [], "pinned but not needed"


# --- the wheel --------------------------------------------------------------------------


def _ignored(folder: str, names: list[str]) -> set[str]:
    return {
        n
        for n in names
        if n.startswith(".") or n in NOT_SOURCES or n.endswith((".egg-info", ".db", ".pyc"))
    }


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The project's wheel, built offline from a copy of the checkout (so that no
    earlier build folder leaks into it and the checkout is left as it was)."""
    base = tmp_path_factory.mktemp("wheel")
    source = base / "manipcat"
    shutil.copytree(ROOT, source, ignore=_ignored)
    out = base / "dist"
    build = subprocess.run(
        [
            *(sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation"),
            *("--no-index", "--quiet", "-w", str(out), str(source)),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert build.returncode == 0, (
        "building the wheel needs the development install (setuptools from the lock): "
        "pip install -c requirements.lock -e '.[dev]'\n" + build.stdout + build.stderr
    )
    (found,) = out.glob("manipcat-*.whl")
    return found


def members(wheel: Path) -> set[str]:
    with zipfile.ZipFile(wheel) as archive:
        return set(archive.namelist())


def checkout_files(folder: str, pattern: str = "**/*") -> set[str]:
    return {
        str(p.relative_to(ROOT / folder).as_posix())
        for p in project_files(f"{folder}/{pattern}")
        if p.is_file() and p.suffix != ".pyc"
    }


def test_every_package_of_the_checkout_is_listed_for_the_wheel():
    """pyproject.toml lists the packages (it maps migrations/ and seeds/ into catalog)."""
    packages = {
        ".".join(p.parent.relative_to(ROOT).parts)
        for folder in ("catalog", "service")
        for p in project_files(f"{folder}/**/__init__.py")
    }
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    assert sorted(packages - listed) == [], "add them to [tool.setuptools] packages"
    assert sorted(listed - packages) == [
        "catalog._migrations",
        "catalog._migrations.versions",
        "catalog._seeds",
    ]


@pytest.mark.slow
def test_the_wheel_carries_the_migrations(wheel):
    expected = {f"catalog/_migrations/{f}" for f in checkout_files("migrations")}
    assert {
        "catalog/_migrations/env.py",
        "catalog/_migrations/script.py.mako",
        "catalog/_migrations/versions/0001_initial.py",
    } <= expected
    assert expected <= members(wheel)


@pytest.mark.slow
def test_the_wheel_carries_the_seeds(wheel):
    expected = {f"catalog/_seeds/{f}" for f in checkout_files("seeds", "*.yaml")}
    assert len(expected) >= 33
    assert expected | {"catalog/_seeds/README.md"} <= members(wheel)


@pytest.mark.slow
def test_the_wheel_carries_the_reference_tables_and_their_licences(wheel):
    expected = {f"catalog/data/{f}" for f in checkout_files("catalog/data")}
    assert len(expected) == 680
    assert expected <= members(wheel)
    with zipfile.ZipFile(wheel) as archive:
        for table in ("serroblib", "parroblib"):
            for name in ("LICENSE.txt", "README.md"):
                member = f"catalog/data/{table}/{name}"
                assert archive.read(member) == (ROOT / member).read_bytes()


@pytest.mark.slow
def test_the_wheel_carries_every_module_and_the_web_page(wheel):
    expected = {f"catalog/{f}" for f in checkout_files("catalog", "**/*.py")}
    expected |= {f"service/{f}" for f in checkout_files("service")}
    assert "service/web/index.html" in expected
    assert expected <= members(wheel)
    tops = {m.partition("/")[0] for m in members(wheel)}
    assert tops == {"catalog", "service", wheel.name.split("-py3")[0] + ".dist-info"}


@pytest.mark.slow
def test_the_wheel_declares_the_dependencies(wheel):
    with zipfile.ZipFile(wheel) as archive:
        (name,) = [m for m in archive.namelist() if m.endswith(".dist-info/METADATA")]
        requires = [
            line.removeprefix("Requires-Dist: ")
            for line in archive.read(name).decode().splitlines()
            if line.startswith("Requires-Dist: ")
        ]
    runtime = {canonicalize_name(Requirement(r).name) for r in requires if "extra ==" not in r}
    assert runtime == requirement_names(runtime_requirements())
    assert "scipy" in runtime


@pytest.mark.slow
def test_a_wheel_install_migrates_seeds_and_analyses_from_any_directory(wheel, tmp_path):
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as archive:
        archive.extractall(site)
    work = tmp_path / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("MANIPCAT_", "PYTHON"))}
    env |= {
        "PYTHONPATH": str(site),
        "MANIPCAT_DATABASE_URL": "sqlite:///catalogue.db",
        "MANIPCAT_FINITE_CHECK": "false",
    }

    def manipcat(*args: str) -> str:
        script = "import sys; from catalog.cli import app; sys.argv[0] = 'manipcat'; app()"
        done = subprocess.run(
            [sys.executable, "-c", script, *args],
            cwd=work,
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
        assert done.returncode == 0, done.stdout + done.stderr
        return done.stdout

    where = subprocess.run(
        [sys.executable, "-c", "import catalog.store as s; print(s.seeds_dir())"],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    assert where.stdout.strip() == str(site / "catalog" / "_seeds")
    upgraded = manipcat("db", "upgrade")
    assert upgraded == f"sqlite:///catalogue.db is at revision {head_revision()}\n"
    assert manipcat("seed").startswith(f"seeded 33 designs from {site / 'catalog' / '_seeds'}")
    analysed = manipcat("analyze", str(site / "catalog" / "_seeds" / "tsai_3upu.yaml"))
    assert analysed.startswith("Tsai 3-UPU translational platform\n")
    assert "end-effector DOM 3, motion 3T0R translational" in analysed
    assert sorted(p.name for p in work.iterdir() if not p.name.endswith(("-wal", "-shm"))) == [
        "catalogue.db"
    ]
