"""People beside a world file, as a user makes them: `whynav world import menge` brings the
scene's people and prints what it did with them, `whynav world generate --people N` puts N
walkers on a generated floor, and the simulator service finds them beside the world."""

from __future__ import annotations

import subprocess
from pathlib import Path

from services.sim.people.spec import load_people, people_path
from services.sim.service import world_people
from services.sim.world import load_world
from tests.commands import WHYNAV
from tests.shared_data import REPO, shared_file


def whynav(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*WHYNAV, *map(str, args)],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=300,
        check=False,
    )


def test_import_brings_the_scenes_people_and_reports_them(tmp_path: Path) -> None:
    folder = shared_file("menge", "openOfficeFlow", "openOfficeFlowS.xml").parent
    out = tmp_path / "flow.json"
    done = whynav("world", "import", "menge", folder, "--out", out)
    assert done.returncode == 0, done.stderr
    assert f"wrote {out} and {people_path(out)}" in done.stdout
    assert "people: 90 of 90 kept from openOfficeFlowS.xml" in done.stdout
    assert "behaviour: 4 goal sets, 5 states, 5 transitions from openOfficeFlowB.xml" in done.stdout
    spec = load_people(people_path(out))
    assert len(spec.people) == 90
    assert world_people(str(out), None) == spec
    assert world_people(str(out), None, no_people=True) is None
    # --no-people: the floor alone, and no stale people beside it.
    done = whynav("world", "import", "menge", folder, "--out", out, "--no-people")
    assert done.returncode == 0, done.stderr
    assert not people_path(out).exists()
    assert "people:" not in done.stdout


def test_the_random_office_keeps_both_people_counts(tmp_path: Path) -> None:
    folder = shared_file("menge", "openOffice-random", "openOffice90S.xml").parent
    for scene, count in (("openOffice30S.xml", 30), ("openOffice90S.xml", 60)):
        out = tmp_path / f"{scene}.json"
        done = whynav("world", "import", "menge", folder, "--scene", scene, "--out", out)
        assert done.returncode == 0, done.stderr
        assert f"people: {count} of {count} kept from {scene}" in done.stdout
        assert len(load_people(people_path(out)).people) == count


def test_generate_puts_walkers_beside_the_floor(tmp_path: Path) -> None:
    out = tmp_path / "floor.json"
    done = whynav(
        "world", "generate", "--seed", "3", "--size", "30x20", "--people", "12", "--out", out
    )
    assert done.returncode == 0, done.stderr
    assert f"12 people in {people_path(out)}" in done.stdout
    spec = load_people(people_path(out))
    assert len(spec.people) == 12
    assert load_world(out).name == "office-3-30x20"
    again = whynav("world", "generate", "--seed", "3", "--size", "30x20", "--out", out)
    assert again.returncode == 0, again.stderr
    assert not people_path(out).exists()
    bad = whynav("world", "generate", "--seed", "3", "--people", "-1", "--out", out)
    assert bad.returncode == 2 and "--people -1" in bad.stderr
