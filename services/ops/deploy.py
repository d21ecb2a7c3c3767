"""`whynav up`, `down`, `status` and `demo`: the four services behind one router as
background processes, pids and logs in a run folder (the deploy scripts wrap these)."""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

from common.keys import DEFAULT_ROBOT, Keys
from common.service import open_session, wait_for_liveliness
from common.zenoh_conf import client_config

RUNS = Path("runs")
SERVICES = ("sim", "spatial_model", "why", "controller")
COMMANDS = {"sim": "sim", "spatial_model": "spatial-model", "why": "why",
            "controller": "controller"}  # fmt: skip


def add_up_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", type=int, default=7447, help="router port on loopback")
    parser.add_argument(
        "--router", metavar="ENDPOINT", help="join this router instead of starting one"
    )
    parser.add_argument("--world", help="world file or shipped name (default: office)")
    parser.add_argument("--targets", default="default", help="target set of the world, or a file")
    parser.add_argument("--robot", default=DEFAULT_ROBOT)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--first", type=int, metavar="N", help="only the first N targets")
    parser.add_argument("--only", nargs="+", choices=SERVICES, help="start only these services")
    parser.add_argument("--realtime", action="store_true", help="pace the robot in real time")


def run_folder(args: argparse.Namespace) -> Path:
    if getattr(args, "router", None):
        name = "".join(c if c.isalnum() else "-" for c in args.router)
        return RUNS / f"up-{args.robot}-{name}"
    return RUNS / f"up-{args.port}"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    try:  # a pid of ours, not one the system has given to someone else since
        return b"services.ops.cli" in Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False


def _start(folder: Path, name: str, args: list[str]) -> int:
    logs = folder / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    with open(logs / f"{name}.log", "ab") as log:
        process = subprocess.Popen(
            [sys.executable, "-m", "services.ops.cli", *args], stdout=log, stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL, start_new_session=True,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )  # fmt: skip
    return process.pid


def _read_state(folder: Path) -> dict[str, object]:
    path = folder / "state.json"
    return json.loads(path.read_text()) if path.exists() else {}


def up(
    args: argparse.Namespace, folder: Path | None = None, ready: Callable[[str], None] | None = None
) -> tuple[int, str, Path]:
    """Start what is asked, the controller last (after `ready(endpoint)`, so that a watcher
    can subscribe before the first decision); returns (status, endpoint, run folder)."""
    folder = folder or run_folder(args)
    state = _read_state(folder)
    pids = state.get("pids", {})
    assert isinstance(pids, dict)
    running = [n for n, p in pids.items() if _alive(int(p))]
    if running:
        print(f"whynav up: {', '.join(running)} already running from {folder}; "
              f"stop them first (deploy/down.sh --port {args.port})", file=sys.stderr)  # fmt: skip
        return 1, "", folder
    folder.mkdir(parents=True, exist_ok=True)
    started: dict[str, int] = {}
    if args.router:
        endpoint = args.router
    else:
        endpoint = f"tcp/127.0.0.1:{args.port}"
        started["router"] = _start(folder, "router", ["router", "--listen", endpoint])
    common = ["--router", endpoint, "--robot", args.robot]
    world = ["--world", args.world] if args.world else []
    plan = {
        "sim": ["sim", *common, *world, *(["--realtime"] if args.realtime else [])],
        "spatial_model": ["spatial-model", *common, "--run-dir", str(folder / "model")],
        "why": ["why", *common, "--profile", getattr(args, "why_profile", "paper")],
        "controller": ["controller", *common, "--targets", args.targets, "--seed",
                       str(args.seed), "--run-dir", str(folder / "controller"), "--linger",
                       "--profile", getattr(args, "profile", "paper"),
                       *(["--first", str(args.first)] if args.first else [])],
    }  # fmt: skip
    keys = Keys(args.robot)
    wanted = args.only or list(SERVICES)
    time.sleep(0.3 if "router" in started else 0)
    session = open_session(client_config(endpoint))
    try:
        for group in (
            [n for n in wanted if n != "controller"],
            [n for n in wanted if n == "controller"],
        ):
            if group == ["controller"] and ready is not None:
                ready(endpoint)
            for name in group:
                started[name] = _start(folder, name, plan[name])
            state = {"endpoint": endpoint, "robot": args.robot, "port": args.port,
                     "pids": started, "started": time.time()}  # fmt: skip
            (folder / "state.json").write_text(json.dumps(state, indent=2))
            for name in group:
                if not wait_for_liveliness(session, keys.alive(name), 60.0):
                    log = (folder / "logs" / f"{name}.log").read_text(errors="replace")[-2000:]
                    print(f"whynav up: {name} did not come up; its log ends:\n{log}",
                          file=sys.stderr)  # fmt: skip
                    down_folder(folder)
                    return 1, endpoint, folder
    finally:
        session.close()
    return 0, endpoint, folder


def how_to_ask(endpoint: str, robot: str) -> str:
    flags = f"--router {endpoint} --robot {robot}"
    return "\n".join([
        f"  .venv/bin/whynav ask why {flags}",
        f"  .venv/bin/whynav ask why-not \"turn left\" {flags}",
        f"  .venv/bin/whynav ask confidence --decision 42 {flags}",
        f"  .venv/bin/whynav ask what-if --x 10 --y 8 --theta 1.57 {flags}",
        f"  .venv/bin/whynav ask --follow {flags}",
        f"  any Zenoh client: get whynav/{robot}/why/explain?decision=latest;question=all",
    ])  # fmt: skip


def down_folder(folder: Path) -> list[str]:
    """Stop the processes a run folder's state names, and only those."""
    state = _read_state(folder)
    pids = state.get("pids", {})
    assert isinstance(pids, dict)
    order = [n for n in ("controller", "why", "spatial_model", "sim", "router") if n in pids]
    stopped = []
    for name in order:
        pid = int(pids[name])
        if not _alive(pid):
            continue
        os.kill(pid, signal.SIGTERM)
        deadline = time.monotonic() + 10
        while _alive(pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        if _alive(pid):
            os.kill(pid, signal.SIGKILL)
        stopped.append(name)
    if state:
        state["pids"] = {}
        (folder / "state.json").write_text(json.dumps(state, indent=2))
    return stopped


def main_up(args: argparse.Namespace) -> int:
    status, endpoint, folder = up(args)
    if status == 0:
        print(f"whynav is up: router {endpoint}, robot {args.robot}, run folder {folder}")
        print("ask from another terminal:\n" + how_to_ask(endpoint, args.robot))
        print(f"stop: deploy/down.sh --port {args.port}" + (f" --router {args.router}"
              if args.router else ""))  # fmt: skip
    return status


def add_down_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", type=int, default=7447)
    parser.add_argument("--router", metavar="ENDPOINT")
    parser.add_argument("--robot", default=DEFAULT_ROBOT)


def main_down(args: argparse.Namespace) -> int:
    folder = run_folder(args)
    if not (folder / "state.json").exists():
        print(f"whynav down: nothing was started from {folder}", file=sys.stderr)
        return 1
    stopped = down_folder(folder)
    print(f"stopped: {', '.join(stopped) or 'nothing was running'} ({folder})")
    return 0


def add_status_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--runs", default=str(RUNS), help="where up.sh keeps its run folders")


def main_status(args: argparse.Namespace) -> int:
    folders = sorted(Path(args.runs).glob("up-*"))
    any_running = False
    for folder in folders:
        state = _read_state(folder)
        pids = state.get("pids", {})
        assert isinstance(pids, dict)
        if not pids:
            continue
        parts = [f"{n} {'running' if _alive(int(p)) else 'stopped'} (pid {p})"
                 for n, p in pids.items()]  # fmt: skip
        any_running |= any(_alive(int(p)) for p in pids.values())
        print(f"{folder}: router {state.get('endpoint')}, robot {state.get('robot')}")
        print("  " + "; ".join(parts))
    if not any_running:
        print("nothing whynav started is running")
    return 0
