"""What a deployment is: the plan of processes (a router and the services, with their
command lines), the folder that holds its state, the few process helpers every part of the
roof needs (start detached, tell whether a pid is still ours, stop within a deadline), and a
started deployment as whoever started it sees it (`Stack`)."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final, Literal

import msgspec

from common.exit_codes import FAILED, TIMEOUT, USAGE
from common.files import write_atomically
from common.keys import DEFAULT_ROBOT
from common.priority import Priority
from common.zenoh_conf import DEFAULT_PORT
from services.controller.profile import load_controller_profile
from services.ops.secure import SecureDeployment
from services.sim.people.track_log import TRACKS_FILE

#: Where deployments keep their folders: ./runs, or the folder $WHYNAV_RUNS names.
RUNS = Path(os.environ.get("WHYNAV_RUNS") or "runs")
#: The services of a deployment, in starting order; the controller comes last so that
#: everything that listens to it (the live view too) is there before its first decision.
SERVICES: Final = ("sim", "spatial_model", "why", "dashboard", "controller")
#: Their `whynav` subcommands.
COMMANDS: Final = {
    "sim": "sim",
    "spatial_model": "spatial-model",
    "why": "why",
    "dashboard": "dashboard",
    "controller": "controller",
    "router": "router",
}
#: Stopping order: who uses others goes first.
STOP_ORDER: Final = ("controller", "dashboard", "why", "spatial_model", "sim", "router")
#: The file, in a secured deployment's secrets folder, of the live view's password.
DASHBOARD_PASSWORD: Final = "dashboard-web.password"
#: What a process marks its command line with, so a pid is known to be ours.
MARK: Final = "services.ops.cli"
#: How long `up` waits for the whole deployment to be ready (s).
READY_TIMEOUT = 300.0


class StackError(Exception):
    """The deployment cannot start or did not come up; `code` is the exit code to use."""

    def __init__(self, message: str, code: int = FAILED) -> None:
        super().__init__(message)
        self.code = code


@dataclass(frozen=True)
class StackOptions:
    """Everything `up`, `demo` and `experiment` decide about a deployment."""

    port: int = DEFAULT_PORT
    #: Join this router instead of starting one.
    router: str | None = None
    world: str | None = None
    targets: str = "default"
    robot: str = DEFAULT_ROBOT
    seed: int = 1
    first: int | None = None
    only: tuple[str, ...] | None = None
    #: Simulated seconds per wall-clock second (1: real time), or None: full speed.
    speed: float | None = None
    profile: str = "paper"
    why_profile: str = "paper"
    #: None: a new run; "latest" or a run id: carry that run on.
    resume: str | None = None
    #: TLS, passwords and access control (services/ops/secure.py).
    secure: bool = False
    #: The live view's HTTP port (0: a free one, chosen at start), or None: no live view.
    http: int | None = None
    http_host: str = "127.0.0.1"
    #: Host names the live view answers to besides its addresses and localhost.
    http_names: tuple[str, ...] = ()
    #: The scheduling of the robot's control loop (the sim and the controller).
    robot_priority: Priority = "normal"

    @property
    def endpoint(self) -> str:
        return self.router or f"tcp/127.0.0.1:{self.port}"

    @property
    def services(self) -> tuple[str, ...]:
        return tuple(
            s
            for s in SERVICES
            if (self.only is None or s in self.only) and (s != "dashboard" or self.http is not None)
        )

    @property
    def url(self) -> str | None:
        """The live view's address, once its port is chosen."""
        if self.http is None or not self.http or "dashboard" not in self.services:
            return None
        host = "127.0.0.1" if self.http_host in ("0.0.0.0", "::") else self.http_host
        return f"http://{f'[{host}]' if ':' in host else host}:{self.http}/"


class DeploymentPlan(msgspec.Struct, kw_only=True):
    """The processes of one deployment, as the supervisor starts them (`plan.json`)."""

    endpoint: str
    robot: str
    own_router: bool
    run: str
    run_folder: str
    #: name -> arguments after `whynav`, in starting order (router first when owned).
    commands: dict[str, list[str]]
    #: The `ops` role's client configuration, for the supervisor's own session (secured).
    ops_config: str | None = None


def make_plan(
    options: StackOptions, run: str, run_folder: Path, secure: SecureDeployment | None = None
) -> DeploymentPlan:
    """The processes of a deployment; secured, each service joins with its role's config."""
    endpoint = secure.endpoint if secure is not None else options.endpoint

    def joining(role: str) -> list[str]:
        if secure is None:
            return ["--router", endpoint, "--robot", options.robot]
        return ["--config", str(secure.configs[role]), "--robot", options.robot]

    world = ["--world", options.world] if options.world else []
    pace = ["--speed", str(options.speed)] if options.speed else []
    ahead = ["--priority", options.robot_priority]
    # The crowd model the learner keeps is the one the controller learns: the same learner.
    rules = load_controller_profile(options.profile).people
    crowd = ["--crowd-learner", rules.learner] if rules is not None else []
    every = {
        "sim": [
            "sim",
            *joining("sim"),
            *world,
            *pace,
            *ahead,
            "--seed",
            str(options.seed),
            "--tracks",
            str(run_folder / "sim" / TRACKS_FILE),
        ],
        "spatial_model": [
            "spatial-model",
            *joining("spatial_model"),
            "--run-dir",
            str(run_folder / "model"),
            *crowd,
            "--crowd-seed",
            str(options.seed),
        ],
        "why": [
            "why",
            *joining("why"),
            "--profile",
            options.why_profile,
            "--run-dir",
            str(run_folder / "why"),
        ],
        "dashboard": [
            "dashboard",
            *joining("dashboard"),
            "--http",
            str(options.http or 0),
            "--http-host",
            options.http_host,
            *[a for name in options.http_names for a in ("--http-name", name)],
            *(
                ["--password-file", str(secure.folder / DASHBOARD_PASSWORD)]
                if secure is not None
                else []
            ),
        ],
        "controller": [
            "controller",
            *joining("controller"),
            "--targets",
            options.targets,
            "--seed",
            str(options.seed),
            "--run-dir",
            str(run_folder / "controller"),
            "--run",
            run,
            "--linger",
            "--profile",
            options.profile,
            *ahead,
            *(["--first", str(options.first)] if options.first else []),
        ],
    }
    commands: dict[str, list[str]] = {}
    if options.router is None:
        if secure is not None:
            commands["router"] = ["router", "--config", str(secure.router_config)]
        else:
            commands["router"] = ["router", "--listen", endpoint]
        # the control loop's round trips pass through it, and so does everyone's traffic:
        # ahead of ordinary processes, but not of the loop itself
        routing = "normal" if options.robot_priority == "normal" else "high"
        commands["router"] += ["--priority", routing]
    for name in options.services:
        commands[name] = every[name]
    ops = str(secure.configs["ops"]) if secure is not None else None
    return DeploymentPlan(
        endpoint=endpoint,
        robot=options.robot,
        own_router=options.router is None,
        run=run,
        run_folder=str(run_folder),
        commands=commands,
        ops_config=ops,
    )


def deployment_folder(options: StackOptions) -> Path:
    if options.router:
        name = "".join(c if c.isalnum() else "-" for c in options.router)
        return RUNS / f"up-{options.robot}-{name}"
    return RUNS / f"up-{options.port}"


# ----------------------------------------------------------------------------- the folder

#: Where a deployment is: `up` has written its plan (starting), the supervisor waits for its
#: owner to open the gate to the controller (gate), everything runs (ready); then stopping and
#: stopped, or failed (the supervisor could not start it: it stays so once stopped).
Phase = Literal["starting", "gate", "ready", "stopping", "stopped", "failed"]
#: Where one service is in the supervisor's hands (the controller is done after its mission,
#: a service that refused its command line failed: neither is restarted).
ServiceState = Literal["planned", "starting", "running", "restarting", "done", "failed", "stopped"]


class ServiceEntry(msgspec.Struct, kw_only=True):
    """One service of a deployment, as the supervisor last wrote it."""

    pid: int | None = None
    state: ServiceState = "stopped"
    restarts: int = 0
    #: When it was last started, on the supervisor's monotonic clock (s).
    started: float = 0.0
    last_exit: int | None = None
    log: str | None = None


class SupervisorEntry(msgspec.Struct, kw_only=True):
    """The supervisor's process, as `up` wrote it once it started it."""

    pid: int
    #: Wall-clock time (s since the epoch).
    started: float


class DeploymentState(msgspec.Struct, kw_only=True):
    """`state.json`: what a deployment is and what of it runs. `up` writes the first one,
    the supervisor every change after, `down` the end. Every field has its default, the
    state of a deployment that never wrote one (no phase, no pids)."""

    endpoint: str | None = None
    robot: str | None = None
    port: int | None = None
    run: str | None = None
    run_folder: str | None = None
    phase: Phase | None = None
    services: dict[str, ServiceEntry] = msgspec.field(default_factory=dict)
    #: When `up` started it: wall-clock time (s since the epoch).
    started: float | None = None
    supervisor: SupervisorEntry | None = None
    #: Why it failed, or a service that refused its command line.
    message: str | None = None


@dataclass
class Folder:
    """A deployment's folder: `state.json` (what runs, written atomically), `plan.json`, the
    supervisor's log, and one `run-ID/` folder per run (logs, decision log, model)."""

    path: Path
    state: DeploymentState = field(default_factory=DeploymentState)
    #: Only its owner may read it (a secured deployment): folders 0700, files 0600.
    private: bool = False

    @property
    def state_file(self) -> Path:
        return self.path / "state.json"

    @property
    def plan_file(self) -> Path:
        return self.path / "plan.json"

    def load(self) -> DeploymentState:
        """The state on disk; an empty one when there is none (or it is no JSON at all).
        StackError (USAGE) for JSON that is not a deployment's state (edited by hand)."""
        try:
            self.state = msgspec.json.decode(self.state_file.read_bytes(), type=DeploymentState)
        except msgspec.ValidationError as e:
            raise StackError(f"{self.state_file} is not a deployment's state: {e}", USAGE) from None
        except (OSError, msgspec.DecodeError):
            self.state = DeploymentState()
        return self.state

    def save(self) -> None:
        """`state` on disk (atomically)."""
        data = msgspec.json.format(msgspec.json.encode(self.state), indent=2)
        write_atomically(self.state_file, data, mode=self.file_mode)

    @property
    def file_mode(self) -> int:
        return 0o600 if self.private else 0o666

    def make(self) -> None:
        """The folder itself, owner-only when private (and whatever it already holds then:
        a run carried on from before the deployment was secured)."""
        self.path.mkdir(parents=True, exist_ok=True, mode=0o700 if self.private else 0o777)
        if self.private:
            owner_only(self.path)

    def runs(self) -> list[str]:
        """Run ids kept here, oldest first."""
        return sorted(p.name[4:] for p in self.path.glob("run-*") if p.is_dir())

    def run_folder(self, run: str) -> Path:
        return self.path / f"run-{run}"

    def new_run(self) -> str:
        """A fresh run id (the time; a suffix if two runs start within a second)."""
        base = time.strftime("%Y%m%d-%H%M%S")
        run, n = base, 1
        while self.run_folder(run).exists():
            n += 1
            run = f"{base}-{n}"
        self.make()
        self.run_folder(run).mkdir(mode=0o700 if self.private else 0o777)
        return run

    def pids(self) -> dict[str, int]:
        """Every pid the state names: the supervisor's and its services'."""
        out: dict[str, int] = {}
        if self.state.supervisor is not None:
            out["supervisor"] = self.state.supervisor.pid
        for name, entry in self.state.services.items():
            if entry.pid:
                out[name] = entry.pid
        return out


# ----------------------------------------------------------------------------- processes


def proc_stat(pid: int) -> list[str] | None:
    """/proc/PID/stat after the command name (its field 3, the state, onward), or None if
    the process is gone (the name is cut off first: it may hold spaces and brackets)."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (OSError, ValueError):
        return None
    return text.rpartition(")")[2].split()


def is_ours(pid: int) -> bool:
    """The pid runs and is a whynav process (not one the system has given to another)."""
    try:
        os.kill(pid, 0)
        cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
    except (OSError, ValueError):
        return False
    fields = proc_stat(pid)
    return fields is not None and MARK.encode() in cmdline and fields[:1] != ["Z"]


def spawn(
    args: list[str],
    log: Path,
    *,
    stdin: int | None = subprocess.DEVNULL,
    detached: bool = True,
    private: bool = False,
    cwd: Path | None = None,
) -> subprocess.Popen[bytes]:
    """`whynav ARGS` as a child process logging to `log` (in a session of its own when
    detached, so a terminal's Ctrl-C reaches only who started it). `private`: it and every
    process it starts make files only their owner can read (umask 077)."""
    log.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(log, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o600 if private else 0o666)
    with os.fdopen(fd, "ab") as out:
        return subprocess.Popen(
            [sys.executable, "-m", MARK, *args],
            stdout=out,
            stderr=subprocess.STDOUT,
            stdin=stdin,
            start_new_session=detached,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
            umask=0o077 if private else -1,
            cwd=cwd,
        )


def owner_only(path: Path) -> None:
    """Every folder under `path` 0700 and every file 0600 (links are left alone)."""
    for folder, _, files in os.walk(path):
        os.chmod(folder, 0o700)
        for name in files:
            file = Path(folder) / name
            if not file.is_symlink():
                os.chmod(file, 0o600)


def scheduling(pid: int) -> str:
    """How the kernel schedules a process's main thread, in a word or two: "realtime",
    "nice -10"; "" for ordinary (or when it cannot be read)."""
    fields = proc_stat(pid)
    if fields is None or len(fields) < 39:
        return ""
    nice, policy = int(fields[16]), int(fields[38])
    if policy in (1, 2):  # SCHED_FIFO, SCHED_RR
        return "realtime"
    return f"nice {nice}" if nice else ""


def stop_pid(pid: int, deadline: float = 5.0, *, is_child: bool = False) -> bool:
    """SIGTERM, then SIGKILL after `deadline` s; True if the process is gone."""
    if not is_ours(pid):
        return True
    try:
        os.kill(pid, signal.SIGTERM)
    except OSError:
        return True
    if _gone_within(pid, deadline, is_child):
        return True
    try:
        os.kill(pid, signal.SIGKILL)
    except OSError:
        return True
    return _gone_within(pid, 5.0, is_child)


def _gone_within(pid: int, seconds: float, is_child: bool) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if is_child:
            try:
                if os.waitpid(pid, os.WNOHANG)[0] == pid:
                    return True
            except ChildProcessError:
                return True
        elif not is_ours(pid):
            return True
        time.sleep(0.02)  # polling the process table: there is nothing to block on
    return not is_ours(pid)


def log_tail(path: Path, chars: int = 2000) -> str:
    try:
        return path.read_text(errors="replace")[-chars:]
    except OSError:
        return "(no log)"


# ----------------------------------------------------------------------------- ports


def port_in_use(port: int, host: str = "127.0.0.1") -> bool:
    """Something listens on the port (or holds it): binding it fails. Connections of an
    earlier router still closing (TIME_WAIT) do not count, as they don't stop a router."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError:
            return True
    return False


def wait_for_port(
    port: int, timeout: float, still_trying: Callable[[], bool], host: str = "127.0.0.1"
) -> bool:
    """True once something accepts connections on the port; False after `timeout` s or as
    soon as `still_trying()` says the process that should open it is gone."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        with socket.socket() as s:
            s.settimeout(0.5)
            if s.connect_ex((host, port)) == 0:
                return True
        if not still_trying():
            return False
        time.sleep(0.05)  # between connection attempts
    return False


def free_port(host: str = "127.0.0.1") -> int:
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


# ----------------------------------------------------------------------------- a started stack


@dataclass
class Stack:
    """A deployment seen from whoever started it."""

    folder: Folder
    options: StackOptions
    run: str
    resumed: bool
    supervisor: subprocess.Popen[bytes]
    secure: SecureDeployment | None = None

    @property
    def endpoint(self) -> str:
        return self.secure.endpoint if self.secure is not None else self.options.endpoint

    def config_of(self, role: str) -> Path | None:
        """A role's client configuration (secured deployments only)."""
        return self.secure.configs[role] if self.secure is not None else None

    @property
    def run_folder(self) -> Path:
        return self.folder.run_folder(self.run)

    def wait_for(self, phase: Phase, timeout: float = READY_TIMEOUT) -> None:
        """Until the supervisor reports `phase`; StackError if it fails or dies first."""
        end = time.monotonic() + timeout
        while True:
            state = self.folder.load()
            if state.phase == phase or (phase == "gate" and state.phase == "ready"):
                return
            if state.phase == "failed" or self.supervisor.poll() is not None:
                message = state.message or log_tail(self.folder.path / "supervisor.log")
                raise StackError(f"the deployment did not start: {message}")
            if time.monotonic() > end:
                raise StackError(
                    f"the deployment was not {phase} within {timeout:.0f} s "
                    f"(logs in {self.run_folder / 'logs'})",
                    TIMEOUT,
                )
            time.sleep(0.1)  # polling the supervisor's state file

    def open_gate(self) -> None:
        """Let an owned supervisor start the controller."""
        self._tell("go")

    def _tell(self, word: str) -> None:
        if self.supervisor.stdin is not None:
            with contextlib.suppress(OSError):
                self.supervisor.stdin.write(word.encode() + b"\n")
                self.supervisor.stdin.flush()

    def stop(self, timeout: float = 30.0) -> list[str]:
        """Stop everything (the supervisor stops its services in order)."""
        if self.supervisor.stdin is not None:
            self._tell("stop")
            with contextlib.suppress(OSError):
                self.supervisor.stdin.close()
        if self.supervisor.poll() is None:
            self.supervisor.send_signal(signal.SIGTERM)
        try:
            self.supervisor.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(OSError):
                os.killpg(self.supervisor.pid, signal.SIGKILL)
            self.supervisor.wait()
        return stop_leftovers(self.folder)


def stop_leftovers(folder: Folder) -> list[str]:
    """Stop any process the state names that still runs (the supervisor was killed)."""
    folder.load()
    stopped = []
    for name, pid in folder.pids().items():
        if is_ours(pid):
            stop_pid(pid, 3.0)
            stopped.append(name)
    return stopped
