"""The README's tour: every command it shows runs and prints what it shows.

Each ``console`` block is a session: ``$ `` lines are commands, the lines after one
are its expected output, ``...`` standing for text left out (a whole line, or part
of one). The commands run in a shell from the repository's folder, one after the
other, each block with a fresh SQLite catalogue filled from the seeds (the block
that seeds starts empty); the PostgreSQL block gets a temporary database in place
of ``manipcat``, and the service block a server of its own in place of
``127.0.0.1:8000``.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from databases import postgres_admin, postgres_database
from servers import serving

from catalog.settings import Settings

__all__ = ["postgres_admin", "postgres_database"]

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
PG_IN_README = "postgresql://postgres@127.0.0.1/manipcat"
#: the files the tour writes in the working directory, written to the test's folder
OUTPUTS = ("report.md", "ur5.urdf", "sphere-designs")


def sessions() -> list[list[tuple[str, list[str]]]]:
    """The console blocks as lists of (command, expected output lines)."""
    out = []
    for block in re.findall(r"```console\n(.*?)```", README, flags=re.S):
        steps: list[tuple[str, list[str]]] = []
        for line in block.splitlines():
            if line.startswith("$ "):
                steps.append((line[2:], []))
            elif steps:
                steps[-1][1].append(line)
        out.append(steps)
    return out


def matches(pattern: str, line: str) -> bool:
    parts = [re.escape(p) for p in pattern.split("...")]
    return re.fullmatch(".*".join(parts), line, flags=re.S) is not None


def assert_shows(expected: list[str], output: str, command: str) -> None:
    """Every expected line appears in the output, in order; ``...`` lines skip."""
    lines = output.splitlines()
    at = 0
    for want in expected:
        if want.strip() == "...":
            continue
        while at < len(lines) and not matches(want, lines[at]):
            at += 1
        assert at < len(lines), f"{command!r} did not print {want!r}; it printed:\n{output}"
        at += 1


def run_session(
    steps: list[tuple[str, list[str]]], env: dict[str, str], replace: dict[str, str]
) -> None:
    exports: list[str] = []
    for command, expected in steps:
        for old, new in replace.items():
            command = command.replace(old, new)
        if command.startswith("export "):
            exports.append(command)
            continue
        script = "\n".join([*exports, command])
        done = subprocess.run(
            ["bash", "-c", script], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300
        )
        shown = list(expected)
        if done.returncode != 0 and not any("error" in line for line in shown):
            pytest.fail(f"{command!r} exited {done.returncode}:\n{done.stdout}\n{done.stderr}")
        assert_shows(shown, done.stdout, command)


def base_env(tmp_path: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("MANIPCAT_")}
    env["MANIPCAT_DATABASE_URL"] = f"sqlite:///{tmp_path / 'manipcat.db'}"
    return env


def test_the_readme_has_a_tour():
    blocks = sessions()
    assert len(blocks) >= 7
    commands = [c for block in blocks for c, _ in block]
    for word in ("analyze", "import", "find", "compare", "report", "db upgrade", "curl"):
        assert any(word in c for c in commands), word


@pytest.mark.parametrize("index", range(len(sessions())))
def test_tour_block(index: int, tmp_path: Path, request: pytest.FixtureRequest):
    steps = sessions()[index]
    env = base_env(tmp_path)
    text = " ".join(c for c, _ in steps)
    replace = {name: str(tmp_path / name) for name in OUTPUTS if name in text}
    if PG_IN_README in text:
        url: str = request.getfixturevalue("postgres_database")
        replace[PG_IN_README] = url.replace("postgresql+psycopg://", "postgresql://")
        steps = [
            (c, [line.replace(PG_IN_README, replace[PG_IN_README]) for line in out])
            for c, out in steps
        ]
    for name in OUTPUTS:
        if name in text:
            steps = [
                (c, [line.replace(name, str(tmp_path / name)) for line in out]) for c, out in steps
            ]
    if not text.startswith("manipcat seed") and PG_IN_README not in text:
        seeded = subprocess.run(
            ["manipcat", "seed"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300
        )
        assert seeded.returncode == 0, seeded.stderr
    if "curl" in text:
        assert shutil.which("curl"), "curl is needed for the service part of the tour"
        with serving(Settings(database_url=env["MANIPCAT_DATABASE_URL"])) as url:
            replace["http://127.0.0.1:8000"] = url
            run_session(steps, env, replace)
        return
    run_session(steps, env, replace)
