"""Folders that ship with the package: reference tables, migrations, seeds.

Every folder is found through :mod:`importlib.resources`, so the same call works
from a checkout, an editable install and a wheel install, whatever the working
directory. The reference tables live inside the package (``catalog/data/``) in
all three. The Alembic migrations and the seed catalogue sit at the top of the
checkout (``migrations/``, ``seeds/``); a wheel carries them inside the package
as ``catalog/_migrations`` and ``catalog/_seeds`` (pyproject.toml maps them), so
:func:`package_folder` looks there first and beside the package second.

- :func:`serroblib_dir`: SerRobLib's serial-chain tables (``mdl_<N>dof/*.csv``).
- :func:`parroblib_dir`: ParRobLib's symmetric parallel robots (``sym_<t>T<r>R/``).

Both are M. Schappler's MIT-licensed tables, each with its ``LICENSE.txt`` and a
``README.md`` naming the upstream repository and commit.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

__all__ = ["package_folder", "parroblib_dir", "serroblib_dir"]


def package_folder(packaged: str, checkout: str | None = None) -> Path:
    """The folder ``catalog/<packaged>`` of the installed package, else ``<checkout>``.

    ``packaged`` is a ``/``-separated path inside the ``catalog`` package;
    ``checkout``, when given, is the folder at the root of the project's checkout
    that a wheel carries as ``packaged`` (an editable install reads it there).
    Raises ``FileNotFoundError`` naming the places looked at when neither is a folder.
    """
    package = files("catalog")
    looked: list[str] = []
    if isinstance(package, Path):
        inside = package.joinpath(*packaged.split("/"))
        if inside.is_dir():
            return inside
        looked.append(str(inside))
        if checkout is not None:
            beside = package.parent / checkout
            if beside.is_dir():
                return beside
            looked.append(str(beside))
    else:
        looked.append(f"catalog/{packaged} ({type(package).__name__}, not a folder on disk)")
    raise FileNotFoundError(
        f"the package's folder {packaged!r} was not found (looked at {', '.join(looked)}): "
        "reinstall manipcat"
    )


def serroblib_dir() -> Path:
    """SerRobLib's tables: ``mdl_1dof/`` to ``mdl_7dof/``, 54 tables of 533 serial chains."""
    return package_folder("data/serroblib")


def parroblib_dir() -> Path:
    """ParRobLib's tables: ``sym_<t>T<r>R/`` per motion type, ``synthesis_result_lists/``."""
    return package_folder("data/parroblib")
