"""When an integration test fails, its report ends with the tails of the services' logs
written while its module ran: a failure seen once in CI can then be read, not guessed at
(pytest keeps only its last few temporary folders, and CI keeps only the output)."""

from __future__ import annotations

import time
from collections.abc import Generator, Iterator
from pathlib import Path

import pytest

#: Lines kept from the end of each log, and logs shown at most.
TAIL_LINES = 60
LOGS_SHOWN = 24

_base: list[Path] = []
_module_started: dict[str, float] = {}


@pytest.fixture(scope="session", autouse=True)
def _temporary_folders(tmp_path_factory: pytest.TempPathFactory) -> None:
    _base.append(tmp_path_factory.getbasetemp())


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item: pytest.Item) -> None:
    _module_started.setdefault(item.nodeid.split("::")[0], time.time())


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(
    item: pytest.Item, call: pytest.CallInfo[None]
) -> Generator[None, pytest.TestReport, None]:
    outcome = yield
    report: pytest.TestReport = outcome.get_result()
    if not report.failed or not _base:
        return
    since = _module_started.get(item.nodeid.split("::")[0], 0.0)
    for path in recent_logs(_base[0], since):
        report.sections.append((f"log {path.relative_to(_base[0])}", tail(path)))


def recent_logs(base: Path, since: float) -> Iterator[Path]:
    """The newest logs under `base` written since `since`, newest first."""
    found = []
    for path in base.rglob("*.log"):
        try:
            modified = path.stat().st_mtime
        except OSError:
            continue
        if modified >= since:
            found.append((modified, path))
    for _, path in sorted(found, reverse=True)[:LOGS_SHOWN]:
        yield path


def tail(path: Path) -> str:
    try:
        with path.open("rb") as f:
            f.seek(0, 2)
            f.seek(max(0, f.tell() - 200 * TAIL_LINES))
            text = f.read().decode("utf-8", "replace")
    except OSError as e:
        return f"(could not be read: {e})"
    return "\n".join(text.splitlines()[-TAIL_LINES:])
