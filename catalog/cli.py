"""The ``manipcat`` command.

Every command takes ``--json`` for machine-readable output (one JSON object per
line). Domain errors print their message (and, with ``--json``, a JSON object
with ``error`` and ``problems``) and the command exits with status 2.

The catalogue commands (``db``, ``seed``, ``import``, ``find`` without ``--in``,
``report``, ``serve``, ``export`` of a stored design) take ``--database-url``, which overrides
``MANIPCAT_DATABASE_URL``; every other setting comes from the environment
(:mod:`catalog.settings`), so the CLI and the service analyse alike. ``import``
and ``seed`` migrate the database first; ``find``, ``report`` and ``db rekey``
need a database at the newest revision. Progress goes to stderr, results to
stdout.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, cast

import typer

from catalog.errors import InputFormatError, ManipcatError, Problem

if TYPE_CHECKING:
    from catalog.catalogue import Catalogue, ImportReport
    from catalog.io.urdf import UrdfOptions
    from catalog.isomorphism import Mapping_
    from catalog.limits import Limits
    from catalog.model import Design
    from catalog.settings import Settings

app = typer.Typer(
    name="manipcat",
    help="Catalogue and classification of serial and parallel manipulators.",
    no_args_is_help=True,
    add_completion=False,
)
enumerate_app = typer.Typer(help="Enumerate topologies.", no_args_is_help=True)
app.add_typer(enumerate_app, name="enumerate")
code_app = typer.Typer(
    help="The serial topology code (n, x0, x1, x2, x3, x4).", no_args_is_help=True
)
app.add_typer(code_app, name="code")
db_app = typer.Typer(
    help="The catalogue database: migrations, schema check, derived data.", no_args_is_help=True
)
app.add_typer(db_app, name="db")

JsonFlag = Annotated[
    bool, typer.Option("--json", help="Machine-readable output, one object per line.")
]
DatabaseUrl = Annotated[
    str | None,
    typer.Option(
        "--database-url",
        help="SQLAlchemy URL of the catalogue (default: MANIPCAT_DATABASE_URL, "
        "else sqlite:///manipcat.db).",
        show_default=False,
    ),
]


EndEffector = Annotated[
    str | None,
    typer.Option(
        "--end-effector",
        help="URDF: the end-effector link (needed when the tree has several leaves).",
        show_default=False,
    ),
]
Configuration = Annotated[
    str | None,
    typer.Option(
        "--configuration",
        help="URDF: where the axes are taken, JOINT=VALUE,... (rad or m; the others at 0), "
        "'generic' for generic values of the others (default: the URDF's zero).",
        show_default=False,
    ),
]
KeepBranches = Annotated[
    bool,
    typer.Option(
        "--keep-branches",
        help="URDF: keep the branches that lead neither to the end-effector nor into a loop.",
    ),
]

Snap = Annotated[
    float,
    typer.Option(
        "--snap",
        min=0.0,
        help="URDF: read joint-origin offsets shorter than this (metres) as zero, for CAD "
        "files whose axes meet a fraction of a millimetre apart (default 0: as written).",
    ),
]


def _urdf_options(
    end_effector: str | None = None,
    configuration: str | None = None,
    keep_branches: bool = False,
    snap: float = 0.0,
) -> UrdfOptions:
    """The URDF reading options of the command line (:class:`catalog.io.urdf.UrdfOptions`)."""
    from catalog.io.urdf import UrdfOptions, parse_configuration

    values, generic = parse_configuration(configuration or "")
    return UrdfOptions(
        end_effector=end_effector,
        configuration=values,
        generic=generic,
        keep_branches=keep_branches,
        snap=snap,
    )


def _is_urdf_file(path: Path) -> bool:
    """A file read as URDF by its suffix (a ``.xacro`` is then refused with a hint)."""
    from catalog.io.urdf import URDF_FILE_SUFFIXES

    return path.suffix.lower() in URDF_FILE_SUFFIXES and not path.is_dir()


def _emit(obj: Any) -> None:
    sys.stdout.write(json.dumps(obj, ensure_ascii=False, allow_nan=False) + "\n")


def _fail(exc: ManipcatError, as_json: bool, source: str | None = None) -> None:
    if as_json:
        data = exc.as_dict()
        if source:
            data["source"] = source
        _emit({"error": data})
    typer.echo(f"error: {exc}", err=True)


class DatabaseError(ManipcatError):
    """The catalogue database cannot be used (unreachable, wrong URL, not migrated)."""

    kind = "database"


def _safe_url(url: str) -> str:
    """The URL with its password hidden."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError

    try:
        return make_url(url).render_as_string(hide_password=True)
    except ArgumentError:
        return "<invalid URL>"


def _settings(**overrides: object) -> Settings:
    """The settings (environment, .env, ``overrides``); a bad value is a ManipcatError."""
    from pydantic import ValidationError

    from catalog.settings import load_settings

    try:
        return load_settings(**overrides)
    except ValidationError as exc:
        problems = [
            Problem(
                "MANIPCAT_" + "_".join(str(part) for part in error["loc"]).upper(), error["msg"]
            )
            for error in exc.errors()
        ]
        listed = "; ".join(str(p) for p in problems)
        raise ManipcatError(f"invalid settings: {listed}", problems) from None


@contextmanager
def _failing(as_json: bool) -> Iterator[None]:
    """Domain and database errors: the message (an object with --json), exit status 2."""
    from sqlalchemy.exc import SQLAlchemyError

    try:
        yield
    except ManipcatError as exc:
        _fail(exc, as_json)
        raise typer.Exit(2) from None
    except SQLAlchemyError as exc:
        detail = str(getattr(exc, "orig", None) or exc).strip().splitlines()
        message = detail[0] if detail else type(exc).__name__
        _fail(DatabaseError(f"database error: {message}", [Problem("database", message)]), as_json)
        raise typer.Exit(2) from None


@contextmanager
def _catalogue(database_url: str | None, *, migrate: bool = False) -> Iterator[Catalogue]:
    """The catalogue with the settings' analysis options, limits, search time budget
    and import workers (migrated first with ``migrate``, else required to be at the
    newest revision); the engine is disposed and the workers stopped on leaving."""
    from catalog.catalogue import Catalogue
    from catalog.store import Repository, make_engine, upgrade
    from catalog.store.database import require_migrated

    settings = _settings(database_url=database_url)
    engine = make_engine(settings.database_url, busy_timeout=settings.busy_timeout)
    try:
        if migrate:
            upgrade(engine)
        else:
            require_migrated(engine)
        with Catalogue.of_settings(Repository(engine), settings) as catalogue:
            yield catalogue
    finally:
        engine.dispose()


class _Progress:
    """A progress line on stderr (rich): a bar when the total is known, else a counter."""

    def __init__(
        self, enabled: bool, description: str, total: int | None = None, unit: str = "read"
    ) -> None:
        self.enabled = enabled
        self.description = description
        self.total = total
        self.unit = unit
        self._progress: Any = None
        self._task: Any = None

    def __enter__(self) -> _Progress:
        if self.enabled:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                SpinnerColumn,
                TextColumn,
                TimeElapsedColumn,
            )

            console = Console(stderr=True)
            columns: list[Any] = [SpinnerColumn()] if console.is_terminal else []
            columns.append(TextColumn("{task.description}"))
            if self.total is not None:
                columns += [BarColumn(), MofNCompleteColumn()]
            else:
                columns += [TextColumn("{task.completed} " + self.unit)]
            columns += [TextColumn("{task.fields[detail]}"), TimeElapsedColumn()]
            self._progress = Progress(*columns, console=console)
            self._progress.start()
            self._task = self._progress.add_task(self.description, total=self.total, detail="")
        return self

    def update(self, completed: int, *, total: int | None = None, detail: str = "") -> None:
        if self._progress is not None:
            self._progress.update(
                self._task, completed=completed, total=total or self.total, detail=detail
            )

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.stop()


def _analyze_items(
    files: list[Path], fmt: str, limits: Limits, urdf: UrdfOptions | None = None
) -> Iterator[tuple[str, Callable[[], tuple[Design, dict[str, Any]]]]]:
    """(source, build) per design in the files, read and validated within ``limits``;
    ``build`` makes the design and extras."""
    from catalog.io.documents import load_design, read_documents

    for path in files:
        if fmt == "urdf" or (fmt == "auto" and _is_urdf_file(path)):
            from catalog.io.urdf import read_urdf_file, urdf_files

            for file in urdf_files(path):

                def build_urdf(file: Path = file) -> tuple[Design, dict[str, Any]]:
                    document = read_urdf_file(file, options=urdf, limits=limits)
                    return load_design(document, source=str(file), limits=limits), {}

                yield str(file), build_urdf
            continue
        if fmt == "serroblib":
            from catalog.io.serroblib import read_tables, row_to_design

            for row in read_tables(path):

                def build_row(row: Any = row) -> tuple[Design, dict[str, Any]]:
                    return row_to_design(row), {"ee_flags_expected": list(row.ee_flags)}

                yield f"{row.file}:{row.line}", build_row
            continue
        for source, data in read_documents(path, fmt=None if fmt == "auto" else fmt, limits=limits):

            def build_doc(data: Any = data, source: str = source) -> tuple[Design, dict[str, Any]]:
                return load_design(data, source=source, limits=limits), {}

            yield source, build_doc


@app.command()
def analyze(
    files: Annotated[
        list[Path], typer.Argument(help="Design files (YAML, JSON, JSONL, URDF) or folders.")
    ],
    fmt: Annotated[
        str,
        typer.Option(
            "--format",
            help="auto (by suffix), yaml, json, jsonl, urdf, or serroblib (SerRobLib tables).",
        ),
    ] = "auto",
    instantaneous: Annotated[
        bool, typer.Option("--instantaneous", help="Skip the finite-mobility check.")
    ] = False,
    characteristic: Annotated[
        bool,
        typer.Option(
            "--characteristic",
            help="Also find which relations are characteristic (break each, recompute).",
        ),
    ] = False,
    end_effector: EndEffector = None,
    configuration: Configuration = None,
    keep_branches: KeepBranches = False,
    snap: Snap = 0.0,
    as_json: JsonFlag = False,
) -> None:
    """Analyse designs: composition, constraints, serial code, DOF, DOM and motion type."""
    from dataclasses import replace

    from catalog.analysis import analyze as analyze_design
    from catalog.analysis import summary

    if fmt not in ("auto", "yaml", "json", "jsonl", "urdf", "serroblib"):
        raise typer.BadParameter(f"unknown format {fmt!r}", param_hint="--format")
    failed = False
    try:
        settings = _settings()
        urdf = _urdf_options(end_effector, configuration, keep_branches, snap)
    except ManipcatError as exc:
        _fail(exc, as_json)
        raise typer.Exit(2) from None
    # the service's analysis options and limits (one place: the settings); --instantaneous
    # turns the finite check off for this call
    options = settings.mobility_options
    if instantaneous:
        options = replace(options, finite=False)
    first = True
    items = _analyze_items(files, fmt, settings.limits, urdf)
    while True:
        try:
            source, build = next(items)
        except StopIteration:
            break
        except ManipcatError as exc:
            _fail(exc, as_json)
            failed = True
            break
        try:
            design, extra = build()
            report = analyze_design(design, options, characteristic=characteristic)
        except ManipcatError as exc:
            _fail(exc, as_json, source)
            failed = True
            continue
        report.update(extra)
        report["source"] = source
        if as_json:
            _emit(report)
        else:
            if not first:
                typer.echo("")
            typer.echo(summary(report))
            first = False
    if failed:
        raise typer.Exit(2)


#: seconds an enumeration may take unless ``--budget`` gives another figure
ENUMERATION_BUDGET = 60.0

Budget = Annotated[
    float,
    typer.Option(
        "--budget",
        min=0.0,
        help="Seconds the enumeration may take; past them it stops with an error (exit status 2).",
    ),
]


def _over_budget(exc: ManipcatError, budget: float) -> ManipcatError:
    """A time-budget error of an enumeration, told in the command's terms."""
    from catalog.errors import TimeBudgetExceededError

    message = f"{exc} (--budget {budget:g} s: give more seconds, or ask for less)"
    return TimeBudgetExceededError(message, [Problem("budget", f"{budget:g} s was not enough")])


@enumerate_app.command("serial")
def enumerate_serial(
    joints: Annotated[
        int, typer.Option("--joints", "-n", help="Number of joints, 1 to 30.", show_default=False)
    ],
    count: Annotated[bool, typer.Option("--count", help="Print the counts only.")] = False,
    max_prismatic: Annotated[
        int, typer.Option("--max-prismatic", min=0, help="At most this many P joints.")
    ] = 3,
    limit: Annotated[
        int | None, typer.Option("--limit", min=0, help="Print at most this many codes.")
    ] = None,
    budget: Budget = ENUMERATION_BUDGET,
    as_json: JsonFlag = False,
) -> None:
    """Serial R/P topologies without supplementary sets (paper section 3).

    With --count the counts are computed without listing the codes, at
    once for any number of joints up to 30. A listing stops after --limit
    codes, or with an error (exit status 2) once the seconds of --budget
    have passed.
    """
    from catalog.errors import TimeBudgetExceededError
    from catalog.topology.serial_code import check_size, code_counts, enumerate_codes

    try:
        check_size(joints, max_prismatic)
        if count:
            counts = code_counts(joints, max_prismatic)
            if as_json:
                _emit(counts)
            else:
                for key, value in counts.items():
                    typer.echo(f"{key:10s} {value}")
            return
        codes = enumerate_codes(joints, max_prismatic, time_budget=budget)
        try:
            for k, code in enumerate(codes):
                if limit is not None and k >= limit:
                    break
                if as_json:
                    _emit({**code.as_dict(), "types": code.types()})
                else:
                    typer.echo(
                        f"{code.types()}  ({code.n}, {code.x0}, {code.x1}, {code.x2}, 0, 0)  "
                        + " ".join(code.situation(i) for i in range(2, code.n + 1))
                    )
        except TimeBudgetExceededError as exc:
            raise _over_budget(exc, budget) from None
    except ManipcatError as exc:
        _fail(exc, as_json)
        raise typer.Exit(2) from None


@enumerate_app.command("chains")
def enumerate_chains_command(
    links: Annotated[int, typer.Option("--links", "-n", help="Number of links, 1 to 16.")],
    dof: Annotated[int, typer.Option("--dof", "-f", help="Planar mobility F.")] = 1,
    count: Annotated[bool, typer.Option("--count", help="Print the count only.")] = False,
    budget: Annotated[
        float,
        typer.Option(
            "--budget",
            "--time-budget",
            min=0.0,
            help="Seconds the enumeration may take; past them it stops with an error "
            "(exit status 2). 14 links take about 4 s to count and 15 s to list; "
            "16 links about 3 and 12 minutes (--budget 1200).",
        ),
    ] = ENUMERATION_BUDGET,
    workers: Annotated[
        int | None,
        typer.Option(min=1, help="With --count: local processes counting the link assortments."),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(help="With --count: a Dask scheduler's address to count on its cluster."),
    ] = None,
    as_json: JsonFlag = False,
) -> None:
    """Planar simple-jointed kinematic chains without rigid sub-chains, one per class.

    Each chain is listed with its joints (pairs of links numbered from 0) and its
    link assortment (``degrees``: how many links have each number of joints). The
    chains are printed as they are generated, in constant memory, and --count
    counts them without building them; past --budget seconds the listing stops
    with an error after the chains already printed.
    """
    from catalog.enumerate import count_chains, degree_counts, enumerate_chain_edges
    from catalog.errors import TimeBudgetExceededError

    try:
        try:
            if count and (workers is not None or scheduler is not None):
                from catalog.parallel import open_executor

                with open_executor(scheduler, workers) as executor:
                    total = count_chains(links, dof, time_budget=budget, executor=executor)
            elif count:
                total = count_chains(links, dof, time_budget=budget)
            if count:
                if as_json:
                    _emit({"links": links, "dof": dof, "count": total})
                else:
                    typer.echo(str(total))
                return
            for edges in enumerate_chain_edges(links, dof, time_budget=budget):
                degrees = degree_counts(edges)
                if as_json:
                    _emit(
                        {
                            "links": links,
                            "dof": dof,
                            "edges": [[a, b] for a, b in edges],
                            "degrees": {str(d): c for d, c in degrees.items()},
                        }
                    )
                else:
                    assortment = " ".join(
                        f"{d}^{c}" for d, c in sorted(degrees.items(), reverse=True)
                    )
                    typer.echo(f"{assortment:16s} " + " ".join(f"{a}-{b}" for a, b in edges))
        except TimeBudgetExceededError as exc:
            raise _over_budget(exc, budget) from None
    except ManipcatError as exc:
        _fail(exc, as_json)
        raise typer.Exit(2) from None


@code_app.command("decode")
def code_decode(
    n: Annotated[int, typer.Argument(help="Number of joints.")],
    x0: Annotated[int, typer.Argument(help="Joint types, bit i-1 = 1 for R.")],
    x1: Annotated[int, typer.Argument(help="Intersection bits.")],
    x2: Annotated[int, typer.Argument(help="Orientation bit pairs.")],
    x3: Annotated[int, typer.Argument(help="Concurrent set.")] = 0,
    x4: Annotated[int, typer.Argument(help="Parallel set.")] = 0,
    seed: Annotated[int | None, typer.Option(help="Seed of the generic geometry.")] = None,
    as_json: JsonFlag = False,
) -> None:
    """A design document with a generic geometry that has exactly the coded relations."""
    import yaml

    from catalog.model import design_dict
    from catalog.topology.serial_code import SerialCode, decode

    try:
        design = decode(SerialCode(n, x0, x1, x2, x3, x4), seed=seed)
    except ManipcatError as exc:
        _fail(exc, as_json)
        raise typer.Exit(2) from None
    data = design_dict(design)
    if as_json:
        _emit(data)
    else:
        typer.echo(yaml.safe_dump(data, sort_keys=False, default_flow_style=None).rstrip())


@app.command()
def matrices(
    file: Annotated[Path, typer.Argument(help="A design file with geometry.")],
    as_json: JsonFlag = False,
) -> None:
    """The paper's per-leg matrices: topology (k, w) of eq. 8 and geometry (n, m, w) of eq. 10."""
    from catalog.io.documents import read_designs
    from catalog.topology.matrices import leg_matrices

    try:
        for design in read_designs(file):
            exported = leg_matrices(design)
            if as_json:
                _emit({"name": design.name, **exported})
                continue
            typer.echo(f"{design.name}  (origin {exported['origin']})")
            for leg in exported["legs"]:
                typer.echo(f"  leg {leg['notation']}: " + " ".join(leg["axes"]))
                typer.echo("    k  " + " ".join(f"{k:>8d}" for k in leg["k"]))
                typer.echo("    w  " + " ".join(f"{w:8.4g}" for w in leg["w"]))
    except ManipcatError as exc:
        _fail(exc, as_json, str(file))
        raise typer.Exit(2) from None


def _one_design(path: Path) -> Design:
    """The single design of a file (an error when it holds none or several); a
    ``.urdf`` file is read as URDF (its loop file beside it included)."""
    from catalog.errors import InputFormatError
    from catalog.io.documents import load_design, read_designs

    if _is_urdf_file(path):
        from catalog.io.urdf import read_urdf_file

        return load_design(read_urdf_file(path), source=str(path))
    designs = list(read_designs(path))
    if len(designs) != 1:
        raise InputFormatError(f"{path}: expected one design, found {len(designs)}")
    return designs[0]


@app.command()
def compare(
    a: Annotated[Path, typer.Argument(help="A design file (one design).")],
    b: Annotated[Path, typer.Argument(help="Another design file (one design).")],
    time_budget: Annotated[
        float, typer.Option("--time-budget", min=0.0, help="Seconds for the search.")
    ] = 5.0,
    as_json: JsonFlag = False,
) -> None:
    """Compare two designs: equal at which levels, the mapping, differences, similarity."""
    from catalog.isomorphism import compare as compare_designs

    try:
        result = compare_designs(_one_design(a), _one_design(b), time_budget=time_budget)
    except ManipcatError as exc:
        _fail(exc, as_json)
        raise typer.Exit(2) from None
    if as_json:
        _emit(result)
        return
    levels = ["composition", "topology", "geometry", "geometry_up_to_scale"]
    for level in levels:
        typer.echo(f"{level:22s} {'equal' if result[level] else 'different'}")
    typer.echo(f"{'similarity':22s} {result['similarity']:.3f} ({result['similarity_method']})")
    if result["mapping"]:
        pairs = ", ".join(f"{x}->{y}" for x, y in result["mapping"]["joints"].items())
        typer.echo(f"{'joint mapping':22s} {pairs}")
    for d in result["differences"]:
        typer.echo(f"  - {d['kind']}: {d['message']}")


def _mapping_text(mapping: Mapping_) -> str:
    joints = ", ".join(f"{a}->{b}" for a, b in mapping.joints.items())
    links = ", ".join(f"{a}->{b}" for a, b in mapping.links.items())
    return f"    joints: {joints}\n    links:  {links}"


@app.command()
def find(
    file: Annotated[Path, typer.Argument(help="The design to look for (one design).")],
    within: Annotated[
        list[Path] | None,
        typer.Option("--in", help="Search these design files or folders instead of the catalogue."),
    ] = None,
    level: Annotated[str, typer.Option("--level", help="composition or topology.")] = "topology",
    ignore_actuation: Annotated[
        bool, typer.Option("--ignore-actuation", help="Match regardless of actuation.")
    ] = False,
    time_budget: Annotated[
        float | None,
        typer.Option(
            "--time-budget",
            min=0.0,
            help="Seconds for the search (default: MANIPCAT_SEARCH_TIME_BUDGET, else 5).",
            show_default=False,
        ),
    ] = None,
    database_url: DatabaseUrl = None,
    as_json: JsonFlag = False,
) -> None:
    """Isomorphic designs: the stored designs (or those of --in) equal to FILE at a level.

    Each hit is printed with its id, its name and the joint and link mapping from
    FILE to it. The catalogue is searched through its index of exact canonical keys.
    """
    from catalog.isomorphism import LEVELS, Collection

    if level not in LEVELS:
        raise typer.BadParameter(f"unknown level {level!r}", param_hint="--level")
    hits: list[tuple[str, str, Mapping_]] = []
    with _failing(as_json):
        query = _one_design(file)
        if within:
            from catalog.io.documents import load_design, read_documents

            collection = Collection()
            for path in within:
                for source, data in read_documents(path):
                    collection.add(source, load_design(data, source=source))
            budget = time_budget if time_budget is not None else _settings().search_time_budget
            for hit in collection.find(
                query, level, actuation=not ignore_actuation, time_budget=budget
            ):
                hits.append((hit.id, collection.get(hit.id).name, hit.mapping))
        else:
            with _catalogue(database_url) as catalogue:
                for found, mapping in catalogue.find(
                    query, level, actuation=not ignore_actuation, time_budget=time_budget
                ):
                    hits.append((found.id, found.name, mapping))
    for ident, name, mapping in hits:
        if as_json:
            _emit({"id": ident, "name": name, "level": level, "mapping": mapping.as_dict()})
        else:
            typer.echo(f"{ident}  ({name})\n{_mapping_text(mapping)}")
    if not hits and not as_json:
        typer.echo("no isomorphic design")


# --- the catalogue ---------------------------------------------------------------------


@db_app.command("upgrade")
def db_upgrade(database_url: DatabaseUrl = None, as_json: JsonFlag = False) -> None:
    """Migrate the catalogue database to the newest revision (an empty one gets every table)."""
    from catalog.store import current_revision, make_engine, upgrade

    with _failing(as_json):
        settings = _settings(database_url=database_url)
        engine = make_engine(settings.database_url, busy_timeout=settings.busy_timeout)
        try:
            upgrade(engine)
            revision = current_revision(engine)
        finally:
            engine.dispose()
    if as_json:
        _emit({"revision": revision})
    else:
        typer.echo(f"{_safe_url(settings.database_url)} is at revision {revision}")


@db_app.command("check")
def db_check(database_url: DatabaseUrl = None, as_json: JsonFlag = False) -> None:
    """Compare the models with the database's schema; exit 1 listing the differences."""
    from catalog.store import check, make_engine
    from catalog.store.database import sqlite_file

    with _failing(as_json):
        settings = _settings(database_url=database_url)
        missing = sqlite_file(settings.database_url)
        if missing is not None and not missing.exists():
            differences = [f"the database file {missing} does not exist"]
        else:
            engine = make_engine(settings.database_url, busy_timeout=settings.busy_timeout)
            try:
                differences = check(engine)
            finally:
                engine.dispose()
    if as_json:
        _emit({"ok": not differences, "differences": differences})
    elif differences:
        typer.echo(f"{_safe_url(settings.database_url)} differs from the models:")
        for line in differences:
            typer.echo(f"  - {line}")
    else:
        typer.echo(f"{_safe_url(settings.database_url)} agrees with the models")
    if differences:
        raise typer.Exit(1)


@db_app.command("rekey")
def db_rekey(
    reanalyse: Annotated[
        bool,
        typer.Option(
            "--reanalyse/--keys-only",
            help="Analyse every design again (the default), or key it again and keep "
            "its stored analysis.",
        ),
    ] = True,
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="A Dask scheduler's address: work on its cluster "
            "(default: MANIPCAT_DASK_SCHEDULER, else this machine)."
        ),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(min=1, help="Local processes (default: MANIPCAT_IMPORT_WORKERS, one a core)."),
    ] = None,
    database_url: DatabaseUrl = None,
    as_json: JsonFlag = False,
) -> None:
    """Recompute the keys, analysis and classification of every stored design.

    Run it after an upgrade of the library that changes the keys, the canonical
    form or the analysis (--keys-only when only the keys changed). Each page of
    designs is worked out on this machine's processes or on a Dask cluster
    (--scheduler). A document the library now rejects is listed and left as it
    is (exit status 2).
    """
    from catalog.parallel import open_executor

    errors: list[dict[str, Any]] = []

    def rejected(ident: str, exc: ManipcatError) -> None:
        errors.append({"id": ident, **exc.as_dict()})

    with (
        _failing(as_json),
        _catalogue(database_url) as catalogue,
        open_executor(
            scheduler or _settings().dask_scheduler, workers or _settings().import_workers
        ) as executor,
        _Progress(not as_json, "rekey", total=catalogue.store.count()) as bar,
    ):
        changed = catalogue.rekey(
            progress=lambda done, total: bar.update(done, total=total),
            on_error=rejected,
            reanalyse=reanalyse,
            executor=executor,
        )
    result: dict[str, Any] = {"rekeyed": changed}
    if errors:
        result["errors"] = errors
    if as_json:
        _emit(result)
    else:
        typer.echo(f"rekeyed {changed} design{'s' if changed != 1 else ''}")
        for error in errors:
            typer.echo(f"  - {error['id']}: {error['message']}", err=True)
    if errors:
        raise typer.Exit(2)


@app.command()
def seed(
    folder: Annotated[
        Path | None,
        typer.Argument(help="A folder of seed designs, *.yaml (default: the project's seeds/)."),
    ] = None,
    database_url: DatabaseUrl = None,
    as_json: JsonFlag = False,
) -> None:
    """Migrate, then load the seed catalogue (all or nothing; seeding again stores nothing)."""
    from catalog.store import seeds_dir

    source = folder if folder is not None else seeds_dir()
    with _failing(as_json):
        if not source.is_dir():
            raise InputFormatError(
                f"{source}: not a folder of seed designs", [Problem(str(source), "not a folder")]
            )
        with _catalogue(database_url, migrate=True) as catalogue:
            stored = catalogue.seed(source)
    if as_json:
        _emit({"seeded": stored})
    else:
        typer.echo(f"seeded {stored} design{'s' if stored != 1 else ''} from {source}")


IMPORT_FORMATS = ("auto", "yaml", "json", "jsonl", "urdf", "serroblib", "parroblib")


def _report_text(report: ImportReport) -> str:
    state = "committed" if report.committed else "nothing committed"
    lines = [
        f"read {report.total}: stored {report.stored}, duplicates {report.duplicates}, "
        f"failed {report.failed} ({report.mode}, dedup {report.dedup}; {state})"
    ]
    for error in report.errors:
        lines.append(f"  error   {error['message']}")
    for duplicate in report.duplicate_items:
        lines.append(f"  duplicate {duplicate['position']} of {duplicate['duplicate_of']}")
    return "\n".join(lines)


@app.command("import")
def import_designs(
    files: Annotated[
        list[Path],
        typer.Argument(
            help="Design files (YAML, JSON, JSON Lines, URDF), folders, zip archives, "
            "SerRobLib tables, or ParRobLib's robots (its root, a motion-type folder, "
            "a family folder)."
        ),
    ],
    fmt: Annotated[
        str,
        typer.Option(
            "--format",
            help="auto (by suffix), yaml, json, jsonl, urdf (a URDF file, or the *.urdf "
            "of a folder), serroblib or parroblib (each robot assembled, one design an "
            "actuation).",
        ),
    ] = "auto",
    mode: Annotated[
        str,
        typer.Option(
            "--mode",
            help="all-or-nothing (one invalid item stores nothing) or per-item "
            "(invalid items are reported and skipped).",
        ),
    ] = "all-or-nothing",
    dedup: Annotated[
        str,
        typer.Option(
            "--dedup",
            help="none, exact (same content) or topology (isomorphic at the topology "
            "level): designs already stored are not stored again.",
        ),
    ] = "exact",
    end_effector: EndEffector = None,
    configuration: Configuration = None,
    keep_branches: KeepBranches = False,
    snap: Snap = 0.0,
    database_url: DatabaseUrl = None,
    as_json: JsonFlag = False,
) -> None:
    """Import designs into the catalogue, streaming (the input is never read whole).

    Prints the report (with --json exactly one object: counts, the id of each
    stored item, each duplicate and each error with its position and field);
    exits with status 2 when any item failed.
    """
    from catalog.catalogue import DEDUP_MODES, IMPORT_MODES
    from catalog.io.bulk import iter_paths

    if fmt not in IMPORT_FORMATS:
        raise typer.BadParameter(
            f"unknown format {fmt!r} (expected one of {', '.join(IMPORT_FORMATS)})",
            param_hint="--format",
        )
    if mode not in IMPORT_MODES:
        raise typer.BadParameter(
            f"unknown mode {mode!r} (expected one of {', '.join(IMPORT_MODES)})",
            param_hint="--mode",
        )
    if dedup not in DEDUP_MODES:
        raise typer.BadParameter(
            f"unknown deduplication {dedup!r} (expected one of {', '.join(DEDUP_MODES)})",
            param_hint="--dedup",
        )
    read_errors: list[dict[str, Any]] = []

    def unreadable(position: str, exc: InputFormatError) -> None:
        problems = [p.as_dict() for p in exc.problems]
        read_errors.append(
            {
                "position": position,
                "field": "",
                "kind": exc.kind,
                "message": str(exc),
                "problems": problems,
            }
        )

    with _failing(as_json):
        urdf = _urdf_options(end_effector, configuration, keep_branches, snap)
        for path in files:
            if not path.exists():
                raise InputFormatError(
                    f"{path}: no such file or directory",
                    [Problem(str(path), "no such file or directory")],
                )
        # per item, an unreadable input (a file, a record) is an error of the report
        # and reading goes on; all or nothing, it ends the import, which stores nothing
        on_error = unreadable if mode == "per-item" else None
        items = iter_paths(
            files, cast("Any", fmt), on_error=on_error, limits=_settings().limits, urdf=urdf
        )
        with (
            _catalogue(database_url, migrate=True) as catalogue,
            _Progress(not as_json, "import") as bar,
        ):

            def progress(report: ImportReport) -> None:
                bar.update(
                    report.total + len(read_errors),
                    detail=f"(stored {report.stored}, duplicates {report.duplicates}, "
                    f"failed {report.failed + len(read_errors)})",
                )

            report = catalogue.import_items(
                items, mode=cast("Any", mode), dedup=cast("Any", dedup), progress=progress
            )
    if read_errors:
        report.errors.extend(read_errors)
        report.failed += len(read_errors)
        report.total += len(read_errors)
    if as_json:
        _emit(report.as_dict())
    else:
        typer.echo(_report_text(report))
    if report.failed:
        raise typer.Exit(2)


EXPORT_FORMATS = ("urdf",)


def _write_text(path: Path, text: str) -> None:
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InputFormatError(
            f"{path}: cannot write: {exc.strerror}",
            [Problem(str(path), f"cannot write: {exc.strerror}")],
        ) from None


@app.command()
def export(
    design: Annotated[
        str, typer.Argument(help="A design file (one design), or a stored design's id.")
    ],
    fmt: Annotated[str, typer.Option("--format", help="urdf.")] = "urdf",
    output: Annotated[
        Path | None,
        typer.Option(
            "--output",
            "-o",
            help="Write to this file, and the loop file beside it (<stem>.yaml) when the "
            "design needs one (default: stdout).",
        ),
    ] = None,
    expand: Annotated[
        bool,
        typer.Option(
            "--expand",
            help="Write the joints URDF lacks (U, C, E, and S joints that close no loop) "
            "as revolute and prismatic joints through dummy links.",
        ),
    ] = False,
    database_url: DatabaseUrl = None,
    as_json: JsonFlag = False,
) -> None:
    """Write a design as URDF (docs/URDF.md).

    DESIGN is a design file, or else the id of a design of the catalogue. A design
    with closed loops (or whose end-effector or actuation the URDF alone cannot
    say) also needs its loop file: give -o PATH, which writes it beside the URDF
    as <stem>.yaml, where the import reads it. With --json and no -o the URDF and
    the loop file are printed as one object.
    """
    from catalog.io.urdf import design_to_urdf

    if fmt not in EXPORT_FORMATS:
        raise typer.BadParameter(
            f"unknown format {fmt!r} (expected one of {', '.join(EXPORT_FORMATS)})",
            param_hint="--format",
        )
    if output is not None and output.suffix.lower() in (".yaml", ".yml"):
        raise typer.BadParameter(
            "the URDF goes to a .urdf file (its loop file is written beside it as .yaml)",
            param_hint="--output",
        )
    with _failing(as_json):
        path = Path(design)
        if path.exists():
            found = _one_design(path)
        else:
            with _catalogue(database_url) as catalogue:
                found = catalogue.store.get(design).design()
        written = design_to_urdf(found, expand=expand)
        loops_path = output.with_suffix(".yaml") if output is not None else None
        if output is None:
            if as_json:
                _emit(
                    {
                        "name": found.name,
                        "format": fmt,
                        "urdf": written.urdf,
                        "loops": written.loops if written.needs_loops else None,
                        "links": written.links,
                        "joints": written.joints,
                    }
                )
                return
            if written.needs_loops:
                raise InputFormatError(
                    f"the URDF of {found.name!r} needs its loop file (closed loops, or the "
                    "end-effector or actuation the URDF cannot say): give -o PATH",
                    [Problem("output", "a design with a loop file is written with -o PATH")],
                )
            sys.stdout.write(written.urdf)
            return
        assert loops_path is not None
        _write_text(output, written.urdf)
        if written.needs_loops:
            _write_text(loops_path, written.loops)
        elif loops_path.exists():
            typer.echo(
                f"note: {loops_path} beside it is read as its loop file when it has a "
                "closed_loop key",
                err=True,
            )
    wrote_loops = str(loops_path) if written.needs_loops else None
    if as_json:
        _emit(
            {
                "name": found.name,
                "format": fmt,
                "output": str(output),
                "loops": wrote_loops,
                "links": written.links,
                "joints": written.joints,
            }
        )
    else:
        also = f" and its loop file to {wrote_loops}" if wrote_loops else ""
        typer.echo(
            f"wrote the URDF of {found.name} ({written.links} links, {written.joints} "
            f"joints) to {output}{also}"
        )


REPORT_FORMATS = ("json", "csv", "md", "html")


@app.command()
def report(
    fmt: Annotated[str, typer.Option("--format", help="json, csv, md or html.")] = "json",
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="Write to this file (default: stdout).")
    ] = None,
    architecture: Annotated[
        str | None, typer.Option(help="serial, parallel, hybrid, closed or open.")
    ] = None,
    legs: Annotated[int | None, typer.Option(help="Number of legs.")] = None,
    notation: Annotated[str | None, typer.Option(help="Notation, e.g. 3-_P_RRR.")] = None,
    dof: Annotated[int | None, typer.Option(help="Degrees of freedom.")] = None,
    dom: Annotated[int | None, typer.Option(help="Degree of mobility of the end-effector.")] = None,
    motion: Annotated[str | None, typer.Option(help="Motion type, e.g. 3T0R.")] = None,
    overconstrained: Annotated[
        bool | None,
        typer.Option("--overconstrained/--not-overconstrained", help="Overconstraint > 0 or 0."),
    ] = None,
    has_geometry: Annotated[
        bool | None,
        typer.Option("--has-geometry/--no-geometry", help="With or without geometry."),
    ] = None,
    text: Annotated[
        str | None, typer.Option(help="A substring of the name or a reference (any case).")
    ] = None,
    title: Annotated[str, typer.Option(help="The report's title.")] = "Classification report",
    parroblib: Annotated[
        bool,
        typer.Option(
            "--parroblib",
            help="The report of the imported ParRobLib robots against the library instead: "
            "per motion-type folder, and every robot whose motion, actuation or joint "
            "groups disagree (in HTML with their composition diagrams).",
        ),
    ] = False,
    database_url: DatabaseUrl = None,
    as_json: JsonFlag = False,
) -> None:
    """The classification report of the catalogue, or of the designs matching the filters.

    With -o the report goes to the file (and --json prints what was written);
    else to stdout. The designs are read page by page and the report written as it
    is produced; an error (a design that cannot be read, the database) comes before
    anything is written.
    """
    from catalog.classify import iter_report
    from catalog.io.parroblib import AGREEMENT_FORMATS, agreement_report

    if parroblib and fmt not in AGREEMENT_FORMATS:
        raise typer.BadParameter(
            f"the ParRobLib report is written as {', '.join(AGREEMENT_FORMATS)}, not {fmt!r}",
            param_hint="--format",
        )
    if fmt not in REPORT_FORMATS:
        raise typer.BadParameter(
            f"unknown format {fmt!r} (expected one of {', '.join(REPORT_FORMATS)})",
            param_hint="--format",
        )
    filters: dict[str, Any] = {
        "architecture": architecture,
        "legs": legs,
        "notation": notation,
        "dof": dof,
        "dom": dom,
        "motion": motion,
        "overconstrained": overconstrained,
        "has_geometry": has_geometry,
        "text": text,
    }
    read = 0
    with _failing(as_json), _catalogue(database_url) as catalogue:

        def records() -> Iterator[Any]:
            nonlocal read
            for record in catalogue.store.iter_all(500, **filters):
                read += 1
                yield record

        if parroblib:
            triples = ((r.id, r.document, r.analysis) for r in records())
            pieces = iter([agreement_report(triples, fmt)])
        else:
            pieces = iter_report(records(), cast("Any", fmt), title=title)
        first = next(pieces)  # every design read and every error raised: nothing written yet
        if output is not None:
            try:
                with output.open("w", encoding="utf-8", newline="") as handle:
                    handle.write(first)
                    for piece in pieces:
                        handle.write(piece)
            except OSError as exc:
                raise InputFormatError(
                    f"{output}: cannot write: {exc.strerror}",
                    [Problem(str(output), f"cannot write: {exc.strerror}")],
                ) from None
        else:
            last = first
            sys.stdout.write(first)
            for piece in pieces:
                sys.stdout.write(piece)
                last = piece or last
            if not last.endswith("\n"):
                sys.stdout.write("\n")
    if output is None:
        return
    if as_json:
        _emit({"output": str(output), "format": fmt, "designs": read})
    else:
        typer.echo(f"wrote the {fmt} report of {read} designs to {output}")


def _budget_seconds(text: str) -> float:
    """``"90"``, ``"90s"``, ``"10m"``, ``"1h"`` as seconds (more than 0)."""
    from catalog.catalogue.synthesis import budget_seconds

    try:
        return budget_seconds(text)
    except InputFormatError as exc:
        raise typer.BadParameter(exc.problems[0].message, param_hint="--budget") from None


@app.command()
def synthesize(
    requirement: Annotated[Path, typer.Argument(help="The requirement (YAML or JSON).")],
    budget: Annotated[
        str | None,
        typer.Option(help="How long to search: seconds, or with a unit (90s, 10m, 1h)."),
    ] = None,
    evaluations: Annotated[
        int | None,
        typer.Option(min=0, help="How many designs to evaluate (instead of a time budget)."),
    ] = None,
    seed: Annotated[int, typer.Option(min=0, help="The seed of the search's random draws.")] = 0,
    method: Annotated[
        str,
        typer.Option(help="genetic (niched by topology class) or random (the baseline)."),
    ] = "genetic",
    out: Annotated[
        Path, typer.Option("--out", help="The folder the distinct designs are written to.")
    ] = Path("synthesis"),
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="A Dask scheduler's address (tcp://host:8786): evaluate on its cluster "
            "(default: MANIPCAT_DASK_SCHEDULER, else this machine)."
        ),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(min=1, help="Local processes evaluating designs (default: one a core)."),
    ] = None,
    store: Annotated[
        bool,
        typer.Option(
            "--store", help="Also store the designs found in the catalogue (--database-url)."
        ),
    ] = False,
    database_url: DatabaseUrl = None,
    as_json: JsonFlag = False,
) -> None:
    """Search for designs that meet a requirement (docs/SYNTHESIS.md).

    Writes each distinct design found (one per topology class) as a YAML design
    document in --out, the run's record as run.json and its report (classes,
    diagrams, convergence plot) as report.md and report.html, and prints, last, one
    object with ``evaluated``, ``valid``, ``classes`` and ``files`` (with --json).
    The same seed and --evaluations give the same designs, on this machine's
    processes or on a Dask cluster; a --budget in time stops wherever the
    evaluations have got to. The search runs over symmetric parallel genomes
    (identical legs about an axis). With --store the designs go into the
    catalogue too, each with its provenance (requirement, run, generation, seed).
    """
    import yaml

    from catalog.parallel import open_executor
    from catalog.synthesis.report import run_report
    from catalog.synthesis.requirement import read_requirement
    from catalog.synthesis.runs import (
        METHODS,
        RunSpec,
        found_document,
        run_id,
        run_record,
        store_found,
        synthesize,
    )

    if method not in METHODS:
        raise typer.BadParameter(
            f"unknown method {method!r} (expected genetic or random)", param_hint="--method"
        )
    if (budget is None) == (evaluations is None):
        raise typer.BadParameter("give one of --budget and --evaluations", param_hint="--budget")
    seconds = _budget_seconds(budget) if budget is not None else None
    with _failing(as_json):
        settings = _settings()
        wanted = read_requirement(requirement)
        spec = RunSpec(wanted, method, seed, evaluations, seconds)
        run = run_id(spec)
        with (
            open_executor(
                scheduler or settings.dask_scheduler, workers or settings.synthesis_workers
            ) as executor,
            _Progress(not as_json, "synthesis", total=evaluations, unit="evaluated") as bar,
        ):

            def progress(result: Any) -> None:
                bar.update(
                    result.evaluated,
                    detail=f"(classes {result.classes}, best distance {result.best[-1]:g})",
                )

            result = synthesize(
                spec, options=settings.mobility_options, executor=executor, progress=progress
            )
            where = executor.where
        stored = None
        if store:
            with _catalogue(database_url) as catalogue:
                stored = store_found(catalogue, spec, result, run)
        record = run_record(spec, result, run, where=where, stored=stored)
        try:
            out.mkdir(parents=True, exist_ok=True)
            files = []
            for k, found in enumerate(result.found, start=1):
                path = out / f"{k:03d}.yaml"
                document = found_document(spec, found, run)
                path.write_text(
                    yaml.safe_dump(document, sort_keys=False, allow_unicode=True), encoding="utf-8"
                )
                files.append(str(path))
            (out / "run.json").write_text(
                json.dumps(record, indent=2, sort_keys=True) + "\n", encoding="utf-8"
            )
            for fmt in ("md", "html"):
                (out / f"report.{fmt}").write_text(run_report(record, fmt), encoding="utf-8")
        except OSError as exc:
            raise InputFormatError(
                f"{out}: cannot write: {exc.strerror}",
                [Problem(str(out), f"cannot write: {exc.strerror}")],
            ) from None
    summary = {
        "run": run,
        "evaluated": result.evaluated,
        "valid": result.valid,
        "classes": result.classes,
        "files": files,
        "record": str(out / "run.json"),
        "best_distance": result.best_distance,
        "seconds": round(result.seconds, 3),
        "seed": seed,
        "method": method,
        "where": where,
        "stored": None if stored is None else [ident for ident, _ in stored],
        "new": None if stored is None else sum(new for _, new in stored),
    }
    if as_json:
        _emit(summary)
    else:
        typer.echo(
            f"evaluated {result.evaluated} ({where}): {result.valid} met the requirement, "
            f"{result.classes} distinct class{'' if result.classes == 1 else 'es'} written to {out}"
            + ("" if stored is None else f", {summary['new']} new in the catalogue")
        )


@app.command()
def serve(
    host: Annotated[str, typer.Option(help="Interface to listen on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(min=1, max=65535, help="Port to listen on.")] = 8000,
    database_url: DatabaseUrl = None,
    as_json: JsonFlag = False,
) -> None:
    """Run the web service (uvicorn). A new database is migrated and seeded on start."""
    import importlib.util

    with _failing(as_json):
        if database_url is not None:
            os.environ["MANIPCAT_DATABASE_URL"] = database_url
        settings = _settings()
        if importlib.util.find_spec("service") is None:
            raise ManipcatError(
                "the web service is not installed (the `service` package is missing)"
            )
    address = f"http://{host}:{port}"
    if as_json:
        _emit({"serving": address, "database_url": _safe_url(settings.database_url)})
    else:
        typer.echo(f"serving {address} (catalogue {_safe_url(settings.database_url)})", err=True)
    import uvicorn

    uvicorn.run("service.app:create_app", factory=True, host=host, port=port)


def main() -> None:  # pragma: no cover - console entry point
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
