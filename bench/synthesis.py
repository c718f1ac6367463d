"""Benchmark of the synthesis, measured by recall. Run: ``python bench/synthesis.py``.

1. Imports ParRobLib's 3T0R and 3T1R folders (the copy the package carries) into
   a new SQLite catalogue, as ``manipcat import --format parroblib`` does, unless
   ``--catalogue URL`` names one that holds them already.
2. For each requirement of ``examples/requirements/`` (3T0R translational, 3T1R
   Schoenflies, 0T3R spherical), ParRobLib's classes: the topology keys of the
   library's robots of that motion folder whose stored analysis meets the
   requirement (the numeric core's figures, actuation included), and, wider, of
   all its robots with a valid actuation (rank loss 0).
3. Runs each search (``--methods``, default genetic and the random baseline) for
   ``--minutes`` on ``--workers`` local processes (default one a core), with the
   catalogue's finite check, and prints per run: evaluations, valid evaluations,
   classes found, best distance, the ParRobLib classes rediscovered (recall), the
   classes found that ParRobLib does not list (in no folder of the catalogue),
   and the check that every class found meets the requirement when analysed
   again from its stored document (never an invalid design kept), and the leg
   codes of ParRobLib's robots (their first leg's serial code, as the catalogue
   encodes it) among those of the classes found.

``--out DIR`` writes each run's record and report (``DIR/<requirement>-<method>/``,
as ``manipcat synthesize`` writes them) and stores the designs found in the
catalogue. Figures: docs/SYNTHESIS.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from catalog.analysis import analyze
from catalog.catalogue import Catalogue
from catalog.errors import InputFormatError
from catalog.io.documents import load_design
from catalog.io.parroblib import iter_documents
from catalog.isomorphism import leg_designs
from catalog.kinematics.motion import MobilityOptions
from catalog.parallel import LocalExecutor
from catalog.resources import parroblib_dir
from catalog.store import Repository, make_engine, upgrade
from catalog.synthesis import Requirement, distance, meets, read_requirement
from catalog.synthesis.report import run_report
from catalog.synthesis.runs import RunSpec, run_record, store_found, synthesize
from catalog.topology.serial_code import encode

ROOT = Path(__file__).resolve().parents[1]
REQUIREMENTS = {
    "3t0r": ("3t0r_translational.yaml", "3T0R"),
    "3t1r": ("3t1r_schoenflies.yaml", "3T1R"),
    "0t3r": ("0t3r_spherical.yaml", None),  # ParRobLib has no spherical folder
}


def import_parroblib(url: str) -> None:
    """ParRobLib's 3T0R and 3T1R folders into the catalogue at ``url``."""
    upgrade(url)
    unbuilt: list[str] = []

    def failed(position: str, error: InputFormatError) -> None:
        unbuilt.append(position)

    with Catalogue(Repository(make_engine(url))) as cat:
        for folder in ("sym_3T0R", "sym_3T1R"):
            start = time.perf_counter()
            report = cat.import_items(
                iter_documents(parroblib_dir() / folder, on_error=failed),
                mode="per-item",
                dedup="none",
            )
            print(
                f"  imported {folder}: {report.stored} designs in "
                f"{time.perf_counter() - start:.0f} s ({len(unbuilt)} robots not built so far)"
            )


def parroblib_classes(url: str, requirement: Requirement, folder: str | None) -> dict[str, Any]:
    """ParRobLib's topology keys: ``meeting`` (the robots of ``folder`` whose analysis
    meets ``requirement``), ``valid`` (those of ``folder`` with rank loss 0) and
    ``all`` (every ParRobLib design of the catalogue)."""
    meeting: set[str] = set()
    valid: set[str] = set()
    every: set[str] = set()
    robots = 0
    engine = make_engine(url)
    try:
        for row in Repository(engine).iter_all():
            source = row.source if isinstance(row.source, dict) else {}
            if source.get("library") != "parroblib":
                continue
            key = row.topology_key
            every.add(key)
            if folder is None or source.get("motion_folder") != folder:
                continue
            if source.get("rank_loss") == 0:
                valid.add(key)
            if distance(requirement, row.analysis) == 0.0:
                meeting.add(key)
                robots += 1
    finally:
        engine.dispose()
    return {"meeting": meeting, "valid": valid, "all": every, "robots": robots}


def leg_code(document: dict[str, Any]) -> tuple[int, ...] | None:
    """The serial code ``(n, x0, x1, x2, x3, x4)`` of a design's first leg, as the
    catalogue encodes it from the leg's axes (None when the leg is no serial chain)."""
    leg = leg_designs(load_design(document))[0]
    code = encode(leg)
    return None if code is None else (code.n, code.x0, code.x1, code.x2, code.x3, code.x4)


def parroblib_leg_codes(url: str, requirement: Requirement, folder: str) -> set[tuple[int, ...]]:
    """The leg codes of the library's robots of ``folder`` that meet ``requirement``."""
    codes: set[tuple[int, ...]] = set()
    engine = make_engine(url)
    try:
        for row in Repository(engine).iter_all():
            source = row.source if isinstance(row.source, dict) else {}
            if source.get("library") != "parroblib" or source.get("motion_folder") != folder:
                continue
            if distance(requirement, row.analysis) == 0.0 and (code := leg_code(row.document)):
                codes.add(code)
    finally:
        engine.dispose()
    return codes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--catalogue", help="a catalogue holding ParRobLib's 3T0R and 3T1R")
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--methods", default="genetic,random")
    parser.add_argument("--requirements", default=",".join(REQUIREMENTS))
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    with tempfile.TemporaryDirectory() as scratch:
        url = args.catalogue or f"sqlite:///{Path(scratch) / 'catalogue.db'}"
        if args.catalogue is None:
            import_parroblib(url)
        options = MobilityOptions()
        for name in args.requirements.split(","):
            file, folder = REQUIREMENTS[name]
            requirement = read_requirement(ROOT / "examples" / "requirements" / file)
            library = parroblib_classes(url, requirement, folder)
            legs = parroblib_leg_codes(url, requirement, folder) if folder else set()
            print(
                f"{name}: ParRobLib {library['robots']} robots meeting the requirement in "
                f"{len(library['meeting'])} classes ({len(library['valid'])} classes valid)"
                if folder
                else f"{name}: no ParRobLib folder"
            )
            for method in args.methods.split(","):
                spec = RunSpec(requirement, method, args.seed, budget=args.minutes * 60.0)
                with LocalExecutor(args.workers) as executor:
                    result = synthesize(spec, options=options, executor=executor)
                    where = executor.where
                keys = {f.topology_key for f in result.found}
                again = sum(
                    meets(requirement, analyze(load_design(f.document), options))
                    for f in result.found
                )
                line = (
                    f"  {method}: {result.evaluated} evaluated in {result.seconds:.0f} s "
                    f"({result.evaluated / max(result.seconds, 1e-9):.0f}/s, {where}), "
                    f"{result.valid} valid, {result.classes} classes, "
                    f"best distance {result.best_distance}, "
                    f"{again} of {result.classes} meet it analysed again"
                )
                if folder:
                    found_legs = {leg_code(f.document) for f in result.found}
                    line += (
                        f"; ParRobLib leg codes among the classes found {len(found_legs & legs)}"
                        f" of {len(legs)}"
                    )
                    found = keys & library["meeting"]
                    wider = keys & library["valid"]
                    line += (
                        f"; ParRobLib classes rediscovered {len(found)} of "
                        f"{len(library['meeting'])}"
                        f" ({len(wider)} of the {len(library['valid'])} valid ones)"
                    )
                line += f"; not in ParRobLib {len(keys - library['all'])}"
                print(line, flush=True)
                if args.out is not None:
                    run = f"bench-{name}-{method}-{args.seed}"
                    with Catalogue(Repository(make_engine(url))) as cat:
                        stored = store_found(cat, spec, result, run)
                    record = run_record(spec, result, run, where=where, stored=stored)
                    folder_out = args.out / f"{name}-{method}"
                    folder_out.mkdir(parents=True, exist_ok=True)
                    (folder_out / "run.json").write_text(json.dumps(record, indent=2))
                    for fmt in ("md", "html"):
                        (folder_out / f"report.{fmt}").write_text(run_report(record, fmt))


if __name__ == "__main__":
    main()
