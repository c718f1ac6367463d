"""Independent check of the numeric core against SerRobLib's end-effector flags.

SerRobLib (M. Schappler, MIT licence) lists, for every serial chain, which of the
end-effector twist components ``vx0 vy0 vz0 wx0 wy0 wz0`` (at the end-effector point,
in base coordinates) the chain can produce; its values come from symbolic
kinematics, ours from the numeric core at a generic configuration.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from catalog.cli import app
from catalog.io.serroblib import read_tables, row_to_design
from catalog.kinematics.motion import MobilityOptions, analyze_mobility
from catalog.resources import serroblib_dir

DATA = Path(
    os.environ.get(
        "MANIPCAT_SERROBLIB",
        serroblib_dir(),
    )
)


@pytest.fixture(scope="module")
def results() -> list[tuple[str, list[int], list[int], int]]:
    out = []
    for row in read_tables(DATA):
        m = analyze_mobility(row_to_design(row))
        out.append((row.name, m.ee_flags, list(row.ee_flags), m.dof))
    return out


def test_every_row_is_analysed(results):
    assert len(results) == 1234


def test_flags_agree_on_at_least_99_percent_of_rows(results):
    disagreements = [(name, got, want) for name, got, want, _ in results if got != want]
    agreement = 1 - len(disagreements) / len(results)
    assert agreement >= 0.99, disagreements
    # docs/KINEMATICS.md lists every disagreement; today there is none
    assert disagreements == []


def test_a_serial_chain_has_as_many_dof_as_joints(results):
    for name, _, _, dof in results:
        assert dof == int(name[1]), name


def test_instantaneous_and_finite_analyses_agree_on_serial_chains():
    for row in list(read_tables(DATA / "mdl_3dof"))[:40]:
        design = row_to_design(row)
        a = analyze_mobility(design)
        b = analyze_mobility(design, MobilityOptions(finite=False))
        assert (a.dof, a.dom, a.motion, a.ee_flags) == (b.dof, b.dom, b.motion, b.ee_flags)


def test_cli_reports_flags_and_expected_flags():
    table = DATA / "mdl_2dof" / "S2RR.csv"
    result = CliRunner().invoke(app, ["analyze", "--format", "serroblib", str(table), "--json"])
    assert result.exit_code == 0, result.output
    objects = [json.loads(line) for line in result.stdout.splitlines()]
    assert objects
    for obj in objects:
        assert obj["ee_flags"] == obj["ee_flags_expected"]
        assert obj["dof"] == 2
        assert obj["notation"] == "RR"
        assert obj["serial_code"]["n"] == 2
