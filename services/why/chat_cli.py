"""`whynav chat`: a conversation with the robot in the terminal. Each line is a question in
free words, read in the context of those before it ("and why not left?", "what about before
that?"); `--follow` prints each decision's why as it comes, `--say` speaks the answers (and,
with --follow, the newest decision whenever the voice is free), `--wav FILE` writes them.
History with the arrow keys (readline); Ctrl-D leaves."""

from __future__ import annotations

import argparse
import secrets
import shutil
import sys
import threading
from collections.abc import Callable
from types import ModuleType

import msgspec
import zenoh

from common.exit_codes import INTERRUPTED, OK, USAGE
from common.keys import Keys
from common.records import ExplainRequest, Explanation
from common.shell import Inbox
from common.units import finite
from common.zenoh_conf import ZenohOptions, add_zenoh_arguments
from services.why.ask_cli import add_speech_arguments
from services.why.asking import Asker, AskFailed, reach_why
from services.why.chat_lines import YOU, failure_line, followed_lines, reply_lines
from services.why.profile import PROFILES
from services.why.saying import Sayer, SpeechQueue

try:  # line editing and history with the arrow keys, where the platform has it
    import readline as _readline

    readline: ModuleType | None = _readline
except ImportError:  # pragma: no cover - every Debian Python has it
    readline = None

#: Lines of history kept for the arrow keys (this session only: nothing is written).
HISTORY = 1000
#: Decisions waiting to be printed with --follow at most (a flood is dropped, not queued).
FOLLOW_CAPACITY = 1000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "Talk with the robot: ask in your own words ('why did you turn left?', 'and why not "
        "straight?', 'are we there yet?', 'where are we?', 'what would you do at 12, 8?'), "
        "each question read in the context of the ones before. Ctrl-D leaves."
    )
    parser.add_argument(
        "--follow",
        action="store_true",
        help="also print each decision's why as it is made",
    )
    parser.add_argument(
        "--profile",
        default="paper",
        choices=PROFILES,
        help="how to word the answers (default: %(default)s)",
    )
    parser.add_argument(
        "--timeout",
        type=finite,
        default=10.0,
        metavar="S",
        help="seconds to wait for the Why service (default: %(default)s)",
    )
    add_speech_arguments(parser)
    add_zenoh_arguments(parser)


class Screen:
    """The terminal, shared by the conversation and the decisions it follows: a line printed
    while a question is being typed goes above it, and the question is shown again."""

    def __init__(self, width: int, interactive: bool) -> None:
        self.width = width
        self.interactive = interactive
        self.typing = False
        self._lock = threading.Lock()

    def show(self, lines: list[str]) -> None:
        with self._lock:
            if self.typing and self.interactive and readline is not None:
                typed = readline.get_line_buffer()
                sys.stdout.write("\r\x1b[K" + "\n".join(lines) + "\n" + YOU + typed)
            else:
                sys.stdout.write("\n".join(lines) + "\n")
            sys.stdout.flush()

    def ask(self) -> str:
        """The next question typed (EOFError at Ctrl-D or the end of the input)."""
        with self._lock:
            self.typing = True
        try:
            line = input(YOU)
        finally:
            with self._lock:
                self.typing = False
        if not self.interactive:  # the question read from a pipe: shown as if typed
            self.show([line])
        return line


def _conversation() -> str:
    return f"chat-{secrets.token_hex(6)}"


def _follow(
    session: zenoh.Session,
    keys: Keys,
    screen: Screen,
    speech: SpeechQueue | None,
    stop: threading.Event,
) -> Callable[[], None]:
    """Print (and queue for speech) each decision's explanation as it comes; the callback
    only hands the sample on, a thread of this command prints. Returns the undeclaring."""
    inbox: Inbox[bytes] = Inbox("chat", FOLLOW_CAPACITY)
    subscriber = session.declare_subscriber(
        keys.why_explanation, lambda s: inbox.offer(s.payload.to_bytes())
    )
    decoder = msgspec.msgpack.Decoder(Explanation)

    def printer() -> None:
        while (payload := inbox.take(stop)) is not None:
            try:
                e = decoder.decode(payload)
            except (msgspec.DecodeError, msgspec.ValidationError):
                continue
            screen.show(followed_lines(e, screen.width))
            if speech is not None and e.answers.why:
                speech.put(e.answers.why)

    thread = threading.Thread(target=printer, name="chat-follow", daemon=True)
    thread.start()

    def undeclare() -> None:
        stop.set()
        subscriber.undeclare()
        thread.join(timeout=1.0)

    return undeclare


def converse(asker: Asker, args: argparse.Namespace, screen: Screen, sayer: Sayer) -> int:
    """Ask each line typed until the input ends; answers printed, and spoken or written."""
    conversation = _conversation()
    speech = SpeechQueue(sayer.answer) if sayer.say and sayer.working else None
    stop = threading.Event()
    undeclare = _follow(asker.session, asker.keys, screen, speech, stop) if args.follow else None
    try:
        while True:
            try:
                text = screen.ask().strip()
            except EOFError:
                screen.show([""])
                return OK
            if not text:
                continue
            request = ExplainRequest(
                text=text[:500], conversation=conversation, profile=args.profile
            )
            try:
                answer = asker.ask_in_words(request)
            except AskFailed as failed:
                screen.show([failure_line(str(failed))])
                continue
            screen.show(reply_lines(answer.explanation, screen.width))
            if speech is not None:
                speech.put(answer.explanation.text, urgent=True)
            elif sayer.working:
                sayer.answer(answer.explanation.text)
    finally:
        if undeclare is not None:
            undeclare()
        if speech is not None:
            speech.close()


def main(args: argparse.Namespace) -> int:
    options = ZenohOptions.from_args(args)
    keys = Keys(args.robot)
    interactive = sys.stdin.isatty()
    width = max(40, shutil.get_terminal_size((100, 24))[0] - 1)
    screen = Screen(width, interactive)
    if readline is not None and interactive:
        readline.set_history_length(HISTORY)
    sayer = Sayer(
        args.say,
        args.wav,
        lambda line: print(f"whynav chat: {line}", file=sys.stderr, flush=True),
        numbered=True,
    )
    if args.wav is not None and not args.wav.parent.is_dir():
        print(f"whynav chat: --wav: no folder {args.wav.parent}", file=sys.stderr)
        return USAGE
    sayer.check()
    try:
        with reach_why(options, keys, args.timeout) as asker:
            print(
                f"Talking with {keys.robot} at {options.router}: ask in your own words; "
                "Ctrl-D leaves.",
                flush=True,
            )
            return converse(asker, args, screen, sayer)
    except AskFailed as failed:
        print(f"whynav chat: {failed}", file=sys.stderr)
        return failed.code
    except KeyboardInterrupt:
        print(file=sys.stderr)
        return INTERRUPTED
