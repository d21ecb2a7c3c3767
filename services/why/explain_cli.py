"""`whynav explain`: decision records in (a file or JSON lines), one JSON answer a line out."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable, Iterator
from typing import IO, Any

import msgspec

from common.records import Answers
from common.validation import RecordError, decode_record_json
from services.why.explainer import OFFLINE_QUESTIONS, answer, check_question, profile_named
from services.why.profile import DEFAULT_PROFILE, PROFILES


class ExplainLine(msgspec.Struct, kw_only=True):
    """One output line of `whynav explain`."""

    decision: int
    profile: str
    tier: str
    answers: Answers
    stats: dict[str, Any]


class ErrorLine(msgspec.Struct, kw_only=True):
    error: str
    message: str
    line: int


class _Alternative(msgspec.Struct):
    """The optional "alternative" a record line may carry beside the record's own fields."""

    alternative: str | None = None


_alternative_decoder = msgspec.json.Decoder(_Alternative)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--record", metavar="FILE", help="one decision record (JSON); - = stdin")
    source.add_argument(
        "--records", metavar="FILE", help="decision records, one JSON object a line; - = stdin"
    )
    parser.add_argument("--profile", default=DEFAULT_PROFILE, choices=PROFILES)
    parser.add_argument(
        "--question",
        default="all",
        choices=OFFLINE_QUESTIONS,
        help="all = why, confidence and why_not; plan = why this route; route = which way "
        "(plan and route need a record with a plan)",
    )
    parser.add_argument(
        "--alternative",
        metavar="ACTION",
        help="the alternative for why-not: an action (left:2) or a phrase (bear left)",
    )


def explain_lines(
    chunks: Iterable[tuple[int, bytes]],
    profile_name: str,
    question: str,
    alternative: str | None,
) -> Iterator[tuple[bool, bytes]]:
    """(ok, encoded JSON line) for each numbered input record, in input order."""
    encoder = msgspec.json.Encoder()
    profile = profile_named(profile_name)
    check_question(question)
    for number, data in chunks:
        try:
            record = decode_record_json(data)
            asked = alternative
            if b'"alternative"' in data:
                asked = _alternative_decoder.decode(data).alternative or alternative
            explained, answers = answer(record, profile, question, asked)
            out = ExplainLine(
                decision=record.decision,
                profile=profile.name,
                tier=explained.tier,
                answers=answers,
                stats=explained.stats,
            )
            yield True, encoder.encode(out)
        except RecordError as e:
            yield False, encoder.encode(ErrorLine(error=e.code, message=e.message, line=number))
        except (msgspec.DecodeError, msgspec.ValidationError) as e:
            error = ErrorLine(error="invalid_record", message=f"alternative: {e}", line=number)
            yield False, encoder.encode(error)


def _numbered_lines(stream: IO[bytes]) -> Iterator[tuple[int, bytes]]:
    for number, line in enumerate(stream, start=1):
        if line.strip():
            yield number, line


def _open(path: str) -> IO[bytes]:
    return sys.stdin.buffer if path == "-" else open(path, "rb")


def main(args: argparse.Namespace) -> int:
    """Explain every record; exit status 1 if any line failed."""
    path = args.record if args.record is not None else args.records
    try:
        stream = _open(path)
    except OSError as e:
        print(f"whynav explain: cannot read {path}: {e.strerror}", file=sys.stderr)
        return 2
    with stream:
        chunks: Iterable[tuple[int, bytes]]
        chunks = [(1, stream.read())] if args.record is not None else _numbered_lines(stream)
        out = sys.stdout.buffer
        failed = False
        batch: list[bytes] = []
        for ok, line in explain_lines(chunks, args.profile, args.question, args.alternative):
            failed |= not ok
            batch.append(line)
            if len(batch) >= 256:
                out.write(b"\n".join(batch) + b"\n")
                batch.clear()
        if batch:
            out.write(b"\n".join(batch) + b"\n")
        out.flush()
    return 1 if failed else 0
