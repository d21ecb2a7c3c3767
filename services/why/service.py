"""The Why service: explains every decision as it arrives (published on `why/explanation`)
and answers `why/explain` from any Zenoh client (interfaces.md, "The explain query")."""

from __future__ import annotations

import argparse
import logging
import math
import queue
import threading
import time

import msgspec

from common.keys import Keys
from common.records import QUESTIONS, Answers, DecisionRecord, ExplainRequest, Explanation
from common.service import (
    JSON,
    MSGPACK,
    Reply,
    Request,
    close_session,
    decode_payload,
    open_session,
    record_publisher,
    serve_queries,
    stop_event_on_signals,
    wait_for_liveliness,
)
from common.validation import RecordError
from common.zenoh_conf import add_zenoh_arguments, session_config
from services.controller.client import ControllerClient
from services.why.answers import explain
from services.why.explainer import answer_text, answers_for, check_question, profile_named
from services.why.index import DecisionIndex

log = logging.getLogger("whynav.why")
FORMATS = ("json", "msgpack", "text")
TEXT = "text/plain;charset=utf-8"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_zenoh_arguments(parser)
    parser.add_argument("--profile", default="paper", choices=("paper", "semaforr-2021"),
                        help="the profile of the published explanations")  # fmt: skip
    parser.add_argument(
        "--catch-up-wait", type=float, default=5.0, metavar="S",
        help="at start, how long to wait for the controller to fetch what was missed",
    )  # fmt: skip


def _number(text: str, field: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise RecordError("bad_parameter", f"{field}: {text!r} is not a number", field) from None
    if not math.isfinite(value):
        raise RecordError("bad_parameter", f"{field}: {text!r} is not finite", field)
    return value


def parse_request(request: Request) -> ExplainRequest:
    """An ExplainRequest from a JSON or MessagePack payload, or from selector parameters."""
    if request.payload:
        ask = decode_payload(request, ExplainRequest)
    else:
        p = request.parameters
        target = None
        if "target" in p:
            parts = p["target"].split(",")
            if len(parts) != 2:
                raise RecordError("bad_parameter", "target: expected X,Y", "target")
            target = (_number(parts[0], "target"), _number(parts[1], "target"))
        decision: int | str | None = p.get("decision")
        ask = ExplainRequest(
            decision=decision, question=p.get("question", "all"),
            alternative=p.get("alternative"),
            x=_number(p["x"], "x") if "x" in p else None,
            y=_number(p["y"], "y") if "y" in p else None,
            theta=_number(p["theta"], "theta") if "theta" in p else None,
            target=target, profile=p.get("profile", "paper"), format=p.get("format", "json"),
        )  # fmt: skip
    check_question(ask.question, QUESTIONS)
    if ask.format not in FORMATS:
        raise RecordError("unknown_format", f"format: {ask.format!r}; expected json, msgpack or "
                          "text", "format")  # fmt: skip
    profile_named(ask.profile)
    return ask


class WhyCore:
    """Answers explain requests from the index; the controller is asked for what-ifs."""

    def __init__(self, index: DecisionIndex, evaluate: object = None) -> None:
        self.index = index
        self.evaluate = evaluate  # (x, y, theta, target) -> DecisionRecord
        self._json = msgspec.json.Encoder()

    def handle(self, request: Request) -> Reply:
        began = time.perf_counter()
        ask = parse_request(request)
        explanation = self._answer(ask)
        explanation.elapsed_ms = (time.perf_counter() - began) * 1e3
        if ask.format == "text":
            return Reply(explanation.text.encode(), TEXT)
        if ask.format == "msgpack":
            return Reply(msgspec.msgpack.encode(explanation), MSGPACK)
        return Reply(self._json.encode(explanation), JSON)

    def _answer(self, ask: ExplainRequest) -> Explanation:
        profile = profile_named(ask.profile)
        if ask.question == "what_if":
            return self._what_if(ask)
        record = ask.record if ask.record is not None else self.index.find(ask.decision)
        stored = self.index.explanation(record) if ask.record is None else None
        if stored is not None and profile.name == stored.profile and ask.alternative is None:
            answers = _pick(stored.answers, ask.question)
            return Explanation(decision=record.decision, question=ask.question,
                               profile=profile.name, tier=stored.tier, text=answer_text(answers),
                               answers=answers, stats=stored.stats)  # fmt: skip
        explained = explain(record, profile)
        answers = answers_for(record, explained, profile, ask.question, ask.alternative)
        return Explanation(decision=record.decision, question=ask.question, profile=profile.name,
                           tier=explained.tier, text=answer_text(answers), answers=answers,
                           stats=explained.stats)  # fmt: skip

    def _what_if(self, ask: ExplainRequest) -> Explanation:
        if ask.x is None or ask.y is None:
            raise RecordError("missing_pose", "x, y: a what-if question needs a pose", "x")
        if not callable(self.evaluate):
            raise RecordError("no_controller", "what_if: no controller to ask", "question")
        record: DecisionRecord = self.evaluate(ask.x, ask.y, ask.theta or 0.0, ask.target)
        profile = profile_named(ask.profile)
        explained = explain(record, profile, hypothetical=True)
        answers = Answers(what_if=explained.why, confidence=explained.confidence)
        return Explanation(decision=0, question="what_if", profile=profile.name,
                           tier=explained.tier, text=explained.why, answers=answers,
                           stats=explained.stats)  # fmt: skip


def _pick(answers: Answers, question: str) -> Answers:
    if question == "all":
        return answers
    if question == "why":
        return Answers(why=answers.why)
    if question == "confidence":
        return Answers(confidence=answers.confidence)
    return Answers(why_not=answers.why_not)


def catch_up(index: DecisionIndex, controller: ControllerClient, run: str, upto: int) -> int:
    """Fetch and explain the decisions of `run` up to `upto` that the index lacks."""
    missing = index.missing(run, upto)
    if not missing:
        return 0
    added = 0
    for record in controller.fetch(missing[0], missing[-1]):
        if record.run == run and index.add(record, live=False) is not None:
            added += 1
    return added


def main(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s why %(levelname)s %(message)s")
    keys = Keys(args.robot)
    stop = stop_event_on_signals()
    inbox: queue.Queue[bytes | None] = queue.Queue()
    index = DecisionIndex(profile=args.profile)
    session = open_session(session_config(args))
    workers: list[threading.Thread] = []
    try:
        controller = ControllerClient(session, keys)
        core = WhyCore(index, controller.evaluate)
        publisher = record_publisher(session, keys.why_explanation)
        subscriber = session.declare_subscriber(
            keys.controller_decision, lambda s: inbox.put(s.payload.to_bytes()))  # fmt: skip
        decoder = msgspec.msgpack.Decoder(DecisionRecord)
        encoder = msgspec.msgpack.Encoder()

        def work() -> None:
            last: dict[str, int] = {}
            while (payload := inbox.get()) is not None:
                try:
                    record = decoder.decode(payload)
                except (msgspec.DecodeError, msgspec.ValidationError) as e:
                    log.warning("ignored a bad decision message: %s", e)
                    continue
                explanation = index.add(record)
                if explanation is not None:
                    publisher.put(encoder.encode(explanation))
                previous = last.get(record.run, 0)
                if record.decision > previous + 1:  # a gap, or history from before we started
                    filled = catch_up(index, controller, record.run, record.decision - 1)
                    log.info("filled a gap of %d decisions before %d", filled, record.decision)
                last[record.run] = max(previous, record.decision)

        worker = threading.Thread(target=work, name="why-explainer", daemon=True)
        worker.start()
        workers.append(serve_queries(session.declare_queryable(keys.why_explain), core.handle,
                                     "why:explain"))  # fmt: skip
        token = session.liveliness().declare_token(keys.alive("why"))
        log.info("serving %s", keys.why_explain)
        if wait_for_liveliness(session, keys.alive("controller"), args.catch_up_wait):
            latest = controller.latest()
            if latest is not None:
                filled = catch_up(index, controller, latest.run, latest.decision)
                log.info("caught up: %d decisions explained from the controller's log", filled)
        stop.wait()
        token.undeclare()
        subscriber.undeclare()
        inbox.put(None)
        worker.join(timeout=10)
    finally:
        close_session(session, workers)
    return 0
