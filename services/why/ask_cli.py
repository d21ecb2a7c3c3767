"""`whynav ask`: the explain query from the terminal, or `--follow` the explanations live."""

from __future__ import annotations

import argparse
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import msgspec
import zenoh

from common.exit_codes import FAILED, INTERRUPTED, OK, USAGE
from common.keys import Keys
from common.records import (
    MAX_FREE_TEXT,
    ExplainRequest,
    Explanation,
    Understanding,
    canonical_question,
)
from common.records import QUESTIONS as RECORD_QUESTIONS
from common.shell import Inbox
from common.units import angle, finite, place
from common.validation import error_message, field_of
from common.zenoh_conf import ZenohOptions, add_zenoh_arguments
from services.why.asking import Asker, AskFailed, reach_why
from services.why.printed import answer_lines
from services.why.profile import PROFILES
from services.why.saying import Sayer
from services.why.speech import ENGINE

#: What `ask` accepts (both spellings of the hyphenated ones) -> the query's question.
#: The questions as people type them on a command line (why-not, what-if).
QUESTIONS = tuple(q.replace("_", "-") for q in RECORD_QUESTIONS)
ACCEPTED = (*QUESTIONS, *(q for q in RECORD_QUESTIONS if q not in QUESTIONS), "how-sure")
FOLLOW_CAPACITY = 10_000
#: The questions --follow answers for every decision (what each published explanation holds).
FOLLOWED = ("why", "why-not", "confidence", "all")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "Ask the robot about its decisions, in your own words ('why did you turn left?', "
        "'are we there yet?', 'what would you do at 12, 8?') or by name. why: why it did "
        "that; why-not ALTERNATIVE: why not something else (an action such as left:2, or "
        "plain words: 'turn left', 'stop', 'go straight'); confidence: how sure it is; "
        "what-if --x --y [--theta]: what it would do there; all: everything about one "
        "decision; plan: why it goes this way (tier 2); route: which way it is going."
    )
    parser.add_argument(
        "question",
        nargs="?",
        default="all",
        metavar="QUESTION",
        help=f"a question in free words, or one of {', '.join(QUESTIONS)} (default: %(default)s)",
    )
    parser.add_argument(
        "words",
        nargs="*",
        metavar="ALTERNATIVE",
        help="for why-not: the alternative, in words or as an action name; after any other "
        "word, the rest of a question in free words",
    )
    parser.add_argument(
        "--decision",
        default="latest",
        metavar="ID",
        help="which decision: an id, or latest (default: %(default)s)",
    )
    parser.add_argument("--x", type=finite, metavar="M", help="what-if: x of the pose (m)")
    parser.add_argument("--y", type=finite, metavar="M", help="what-if: y of the pose (m)")
    parser.add_argument(
        "--theta",
        type=angle,
        default=0.0,
        metavar="ANGLE",
        help="what-if: heading, radians counter-clockwise from +x, or degrees as 90deg "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--target",
        nargs=2,
        type=finite,
        metavar=("X", "Y"),
        help="what-if: the target to head for (m; default: the current one)",
    )
    parser.add_argument(
        "--profile",
        default="paper",
        choices=PROFILES,
        help="how to word the answers (default: %(default)s)",
    )
    parser.add_argument("--json", action="store_true", help="print the whole reply as JSON")
    parser.add_argument(
        "--conversation",
        metavar="ID",
        help="a question in free words: read it in the context of the conversation ID (any "
        "id of yours: letters, digits, _ . : -), so that follow-ups such as 'and why not "
        "left?' or 'what about before that?' work from one command to the next",
    )
    add_speech_arguments(parser)
    parser.add_argument(
        "--follow",
        action="store_true",
        help="print the answer to QUESTION for every decision as it is made",
    )
    parser.add_argument(
        "--timeout",
        type=finite,
        default=10.0,
        metavar="S",
        help="seconds to wait for the Why service (default: %(default)s)",
    )
    add_zenoh_arguments(parser)


class AskError(Exception):
    """A mistake in the command line, said plainly; exits with USAGE."""


@dataclass(frozen=True)
class Asked:
    """What the command line asks: a question by name (with a why-not's alternative), or a
    question in free words (`text`)."""

    question: str = "all"
    alternative: str | None = None
    text: str | None = None


def add_speech_arguments(parser: argparse.ArgumentParser) -> None:
    speech = parser.add_mutually_exclusive_group()
    speech.add_argument(
        "--say",
        action="store_true",
        help=f"also say each answer aloud ({ENGINE}; without it the answers are printed only)",
    )
    speech.add_argument(
        "--wav",
        type=Path,
        metavar="FILE",
        help="write each answer, spoken, to a WAV file instead of saying it",
    )


def asked_of(args: argparse.Namespace) -> Asked:
    """What the command line asks, or AskError for words and options that don't fit. Words
    that begin with no question's name, or follow one that takes none (anything but
    why-not), are a question in free words: `whynav ask why did you stop`."""
    named = args.question.lower() in ACCEPTED
    words = " ".join(args.words).strip()
    question = canonical_question(args.question) if named else ""
    if not named or (words and question != "why_not"):
        text = " ".join([args.question, *args.words]).strip()
        if not text:
            raise AskError("give a question: whynav ask 'why did you turn left?'")
        if args.x is not None or args.y is not None or args.target:
            raise AskError(
                "--x/--y/--target are for what-if; in words, say the place: whynav ask "
                "'what would you do at 12, 8?'"
            )
        if args.follow:
            raise AskError(
                f"--follow takes a question by name ({', '.join(FOLLOWED)}), not free words"
            )
        return Asked(text=text)
    if args.conversation is not None:
        raise AskError("--conversation is for a question in free words")
    if question == "what_if" and (args.x is None or args.y is None):
        raise AskError("what-if needs a pose: give --x and --y in metres (and --theta)")
    if question != "what_if" and (args.x is not None or args.y is not None):
        raise AskError("--x/--y/--theta/--target are for what-if only")
    return Asked(question, words or None)


def selector(args: argparse.Namespace, keys: Keys, question: str, alternative: str | None) -> str:
    params = [f"question={question}", f"profile={args.profile}", "format=json"]
    if question == "what_if":
        params += [f"x={args.x}", f"y={args.y}", f"theta={args.theta}"]
        if args.target:
            params.append(f"target={args.target[0]},{args.target[1]}")
    else:
        params.append(f"decision={args.decision}")
    if alternative:
        params.append(f"alternative={alternative.replace(';', ' ')}")
    return f"{keys.why_explain}?{';'.join(params)}"


def in_words(args: argparse.Namespace, text: str) -> ExplainRequest:
    """The explain query for a question in free words; AskError naming what is wrong."""
    decision: int | str = args.decision
    if isinstance(decision, str) and decision.strip().isdigit():
        decision = int(decision)
    fields = {"text": text, "decision": decision, "profile": args.profile}
    if args.conversation is not None:
        fields["conversation"] = args.conversation
    try:
        return msgspec.convert(fields, ExplainRequest)
    except msgspec.ValidationError as e:
        field = field_of(e)
        if field == "conversation":
            raise AskError(
                f"--conversation: {args.conversation[:40]!r} is no id (up to 64 letters, "
                "digits and _ . : -)"
            ) from None
        if field == "text":
            raise AskError(
                f"the question is {len(text)} characters long; ask in at most {MAX_FREE_TEXT}"
            ) from None
        raise AskError(error_message(e)) from None


def lines_of(e: Explanation, question: str, alternative: str | None = None) -> Iterator[str]:
    """The answer to `question` about one explanation, as lines for a person."""
    if e.decision:
        about = f"decision {e.decision}"
        if e.task is not None:
            about += f", target {e.task + 1}"
    else:
        about = "what if" if e.question == "what_if" else "no decision"
    if e.tier is not None:
        about += f", {e.tier}"
    if e.understood is not None:
        about += f"; understood: {understood_as(e.understood)}"
    yield f"[{about}]"
    yield from answer_lines(e.answers, question, alternative)


def understood_as(u: Understanding) -> str:
    """What a question in free words was taken for, briefly: "why-not left:3"."""
    said = u.question.replace("_", "-")
    if u.question == "why_not" and u.alternative:
        said += f" {u.alternative}"
    if u.question == "what_if" and u.x is not None and u.y is not None:
        said += f" at {place(u.x, u.y)}"
    if u.question == "clarify":
        said += " (" + " or ".join(r.question.replace("_", "-") for r in u.readings) + ")"
    return said


def main(args: argparse.Namespace) -> int:
    options = ZenohOptions.from_args(args)
    try:
        asked = asked_of(args)
        request = in_words(args, asked.text) if asked.text is not None else None
    except AskError as e:
        print(f"whynav ask: {e}", file=sys.stderr)
        return USAGE
    keys = Keys(args.robot)
    try:
        with reach_why(options, keys, args.timeout) as asker:
            if args.follow:
                return _follow(asker.session, keys, asked.question, args.json)
            query = selector(args, keys, asked.question, asked.alternative)
            return _ask(asker, query, request, asked.question, args)
    except AskFailed as failed:
        print(f"whynav ask: {failed}", file=sys.stderr)
        return failed.code
    except KeyboardInterrupt:
        return INTERRUPTED


def _ask(
    asker: Asker,
    query: str,
    request: ExplainRequest | None,
    question: str,
    args: argparse.Namespace,
) -> int:
    try:
        answer = asker.ask_in_words(request) if request is not None else asker.ask(query)
    except AskFailed as failed:
        print(f"whynav ask: {failed}", file=sys.stderr)
        return failed.code
    said = answer.explanation
    if args.json:
        print(answer.data.decode())
    else:
        asked = said.understood.question if said.understood is not None else question
        print("\n".join(lines_of(said, asked)), flush=True)
    sayer = Sayer(args.say, args.wav, lambda line: print(f"whynav ask: {line}", file=sys.stderr))
    if sayer.working and sayer.check():
        sayer.answer(said.text)
    return FAILED if args.wav is not None and sayer.written == 0 else OK


def _follow(session: zenoh.Session, keys: Keys, question: str, as_json: bool) -> int:
    inbox: Inbox[bytes] = Inbox("ask", FOLLOW_CAPACITY)
    subscriber = session.declare_subscriber(
        keys.why_explanation, lambda s: inbox.offer(s.payload.to_bytes())
    )
    decoder = msgspec.msgpack.Decoder(Explanation)
    never = threading.Event()
    try:
        while (payload := inbox.take(never)) is not None:
            explanation = decoder.decode(payload)
            if as_json:
                print(msgspec.json.encode(explanation).decode(), flush=True)
            else:
                print("\n".join(lines_of(explanation, question)), flush=True)
    finally:
        subscriber.undeclare()
    return OK
