"""The Why service: explains every decision as it arrives (published on `why/explanation`)
and answers `why/explain` from any Zenoh client (docs/interfaces.md, "The explain query")."""

from __future__ import annotations

import argparse
import logging
import math
import time
from collections.abc import Callable

import msgspec

from common.clients.controller import FETCH_CHUNK, ControllerClient
from common.exit_codes import NO_ROUTER, OK
from common.records import QUESTIONS, Answers, DecisionRecord, ExplainRequest, Explanation
from common.requests import JSON, MSGPACK, Reply, Request, decode_payload
from common.shell import Inbox, NoRouter, Shell, Stopped, configure_logging, no_router_message
from common.validation import RecordError
from common.zenoh_conf import ZenohOptions, add_zenoh_arguments
from services.why.answers import explain
from services.why.explainer import answers_for, check_question, explanation_of, profile_named
from services.why.index import DecisionIndex

log = logging.getLogger("whynav.why")
FORMATS = ("json", "msgpack", "text")
TEXT = "text/plain;charset=utf-8"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_zenoh_arguments(parser, service=True)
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
    ask.question = check_question(ask.question, QUESTIONS)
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
            return explanation_of(record, ask.question, profile.name, stored.tier, answers,
                                  stored.stats)  # fmt: skip
        explained = explain(record, profile)
        answers = answers_for(record, explained, profile, ask.question, ask.alternative)
        return explanation_of(record, ask.question, profile.name, explained.tier, answers,
                              explained.stats)  # fmt: skip

    def _what_if(self, ask: ExplainRequest) -> Explanation:
        if ask.x is None or ask.y is None:
            raise RecordError("missing_pose", "x, y: a what-if question needs a pose", "x")
        if not callable(self.evaluate):
            raise RecordError("no_controller", "what_if: no controller to ask", "question")
        record: DecisionRecord = self.evaluate(ask.x, ask.y, ask.theta or 0.0, ask.target)
        profile = profile_named(ask.profile)
        explained = explain(record, profile, hypothetical=True)
        answers = Answers(what_if=explained.why, confidence=explained.confidence)
        return explanation_of(record, "what_if", profile.name, explained.tier, answers,
                              explained.stats, text=explained.why)  # fmt: skip


def _pick(answers: Answers, question: str) -> Answers:
    if question == "all":
        return answers
    if question == "why":
        return Answers(why=answers.why)
    if question == "confidence":
        return Answers(confidence=answers.confidence)
    return Answers(why_not=answers.why_not)


#: Decisions waiting to be explained at most (beyond it they are dropped and fetched again
#: from the controller's log as a gap).
INBOX_CAPACITY = 50_000
#: Gaps waiting to be filled at most.
GAPS_CAPACITY = 1_000


def catch_up(
    index: DecisionIndex,
    controller: ControllerClient,
    run: str,
    first: int,
    last: int,
    publish: Callable[[Explanation], None],
) -> int:
    """Fetch, explain and publish the decisions first..last of `run` that the index lacks."""
    missing = [i for i in index.missing(run, last) if i >= first]
    added = 0
    for start in range(0, len(missing), FETCH_CHUNK):
        chunk = missing[start : start + FETCH_CHUNK]
        for record in controller.fetch(chunk[0], chunk[-1]):
            if record.run != run:
                continue
            explanation = index.add(record, live=False)
            if explanation is not None:
                publish(explanation)
                added += 1
    return added


def main(args: argparse.Namespace) -> int:
    configure_logging("why")
    try:
        with Shell("why", ZenohOptions.from_args(args)) as shell:
            serve(shell, DecisionIndex(profile=args.profile), args.catch_up_wait)
    except NoRouter as e:
        log.error("%s", no_router_message(str(e)))
        return NO_ROUTER
    except Stopped:
        pass
    log.info("stopped")
    return OK


def serve(shell: Shell, index: DecisionIndex, catch_up_wait: float) -> None:
    """Explain every decision as it comes, fill gaps from the controller's log on a worker
    of their own (so the newest decisions never wait behind old ones), answer questions."""
    keys = shell.keys
    controller = ControllerClient(shell)
    core = WhyCore(index, controller.evaluate)
    publisher = shell.publisher(keys.why_explanation)
    encoder = msgspec.msgpack.Encoder()
    decoder = msgspec.msgpack.Decoder(DecisionRecord)
    inbox: Inbox[tuple[str, bytes]] = Inbox("why", INBOX_CAPACITY)
    gaps: Inbox[tuple[str, int, int]] = Inbox("why-gaps", GAPS_CAPACITY)

    def publish(explanation: Explanation) -> None:
        publisher.put(encoder.encode(explanation))

    def explain_live() -> None:
        last: dict[str, int] = {}
        while (item := inbox.take(shell.stop)) is not None:
            try:
                record = decoder.decode(item[1])
            except (msgspec.DecodeError, msgspec.ValidationError) as e:
                log.warning("ignored a bad decision message: %s", str(e)[:200])
                continue
            explanation = index.add(record)
            if explanation is not None:
                publish(explanation)
            previous = last.get(record.run, 0)
            if record.decision > previous + 1:  # a gap, or history from before we started
                gaps.offer((record.run, previous + 1, record.decision - 1))
            last[record.run] = max(previous, record.decision)

    def fill_gaps() -> None:
        if shell.wait_for("controller", catch_up_wait, what="the controller"):
            latest = controller.latest()
            if latest is not None:
                gaps.offer((latest.run, 1, latest.decision))
        while (gap := gaps.take(shell.stop)) is not None:
            run, first, last = gap
            filled = catch_up(index, controller, run, first, last, publish)
            if filled:
                log.info("explained %d missed decisions (%d..%d) from the controller's log",
                         filled, first, last)  # fmt: skip

    shell.subscribe(keys.controller_decision, inbox, "decision")
    shell.worker(explain_live, "why-explainer")
    shell.serve(keys.why_explain, core.handle, workers=4)
    shell.announce()
    log.info("serving %s", keys.why_explain)
    shell.worker(fill_gaps, "why-catch-up")
    shell.run()
