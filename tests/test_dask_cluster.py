"""Work on a Dask cluster gives what the local work gives: a synthesis finds the
same set, a rekey repairs the same rows, a count of chains is the same count.

The cluster is a ``distributed.LocalCluster`` started in this process (two
workers of one thread, on TCP so that the CLI can reach its scheduler by
address, as it would a remote one).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import distributed
import pytest
from sqlalchemy import update
from typer.testing import CliRunner

from catalog.cli import app
from catalog.kinematics.motion import MobilityOptions
from catalog.parallel import DaskExecutor, LocalExecutor, SchedulerError
from catalog.store import Repository, make_engine
from catalog.store.models import DesignRow
from catalog.synthesis import read_requirement
from catalog.synthesis.runs import RunSpec, synthesize

ROOT = Path(__file__).resolve().parents[1]
SPHERICAL = read_requirement(ROOT / "examples" / "requirements" / "0t3r_spherical.yaml")
TRANSLATIONAL = read_requirement(ROOT / "examples" / "requirements" / "3t0r_translational.yaml")
FAST = MobilityOptions(finite=False)


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address=None,
    ) as local:
        yield local


def _found(result: Any) -> list[tuple[str | None, int, int, dict[str, Any]]]:
    return [(f.topology_key, f.generation, f.index, f.document) for f in result.found]


@pytest.mark.parametrize("method", ["genetic", "random"])
def test_a_run_on_the_cluster_finds_the_same_set_as_the_local_run(
    cluster: Any, method: str
) -> None:
    spec = RunSpec(SPHERICAL, method, seed=8, evaluations=96)  # type: ignore[arg-type]
    local = synthesize(spec, options=FAST, executor=LocalExecutor(1))
    with distributed.Client(cluster, set_as_default=False) as client:
        on_cluster = synthesize(spec, options=FAST, executor=DaskExecutor(client))
    assert local.evaluated == on_cluster.evaluated == 96
    assert local.classes >= 2  # spherical 3-RRR classes: some are found in 96 evaluations
    assert _found(on_cluster) == _found(local)
    assert on_cluster.best == local.best
    assert on_cluster.valid == local.valid
    assert [c[0] for c in on_cluster.convergence] == [c[0] for c in local.convergence]


def test_the_cli_evaluates_on_a_scheduler_given_by_address(cluster: Any, tmp_path: Path) -> None:
    requirement = ROOT / "examples" / "requirements" / "3t0r_translational.yaml"
    env = {"MANIPCAT_FINITE_CHECK": "false"}
    outputs = []
    for folder, extra in (
        ("local", ["--workers", "1"]),
        ("dask", ["--scheduler", cluster.scheduler_address]),
    ):
        args = ["synthesize", str(requirement), "--evaluations", "40", "--seed", "6"]
        args += ["--out", str(tmp_path / folder), "--json", *extra]
        result = CliRunner().invoke(app, args, env=env)
        assert result.exit_code == 0, result.output
        outputs.append(json.loads(result.output.splitlines()[-1]))
    local, dask = outputs
    assert dask["where"] == f"dask {cluster.scheduler_address}"
    assert local["classes"] == dask["classes"] >= 1
    for a, b in zip(local["files"], dask["files"], strict=True):
        assert Path(a).read_text() == Path(b).read_text()


def test_a_scheduler_that_does_not_answer_is_named() -> None:
    with pytest.raises(SchedulerError) as raised:
        DaskExecutor.connect("tcp://127.0.0.1:9", timeout=1.0)
    assert raised.value.problems[0].field == "scheduler"
    assert raised.value.kind == "scheduler-unavailable"


def test_a_rekey_on_the_cluster_repairs_what_a_local_rekey_repairs(
    cluster: Any, tmp_path: Path
) -> None:
    url = f"sqlite:///{tmp_path / 'catalogue.db'}"
    runner = CliRunner()
    assert runner.invoke(app, ["seed", "--database-url", url, "--json"]).exit_code == 0
    engine = make_engine(url)
    try:
        rows = Repository(engine).list(limit=2)[0]
        with engine.begin() as connection:
            for row in rows:
                connection.execute(
                    update(DesignRow).where(DesignRow.id == row.id).values(topology_key="stale")
                )
        args = ["db", "rekey", "--scheduler", cluster.scheduler_address, "--database-url", url]
        result = runner.invoke(app, [*args, "--json"])
        assert result.exit_code == 0, result.output
        assert json.loads(result.output.splitlines()[-1]) == {"rekeyed": 2}
        for row in rows:
            assert Repository(engine).get(row.id).topology_key == row.topology_key
    finally:
        engine.dispose()


def test_chains_counted_on_the_cluster_are_the_published_count(cluster: Any) -> None:
    """12 links of 1 DOF: 6 856 chains, each link assortment counted on the cluster."""
    args = ["enumerate", "chains", "-n", "12", "--count", "--json"]
    result = CliRunner().invoke(app, [*args, "--scheduler", cluster.scheduler_address])
    assert result.exit_code == 0, result.output
    assert json.loads(result.output) == {"links": 12, "dof": 1, "count": 6856}
