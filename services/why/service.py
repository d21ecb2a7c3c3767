"""The Why service: explains every decision as it arrives (published on `why/explanation`)
and answers `why/explain` from any Zenoh client (docs/interfaces.md, "The explain query")."""

from __future__ import annotations

import argparse
import logging
from collections.abc import Callable
from pathlib import Path

import msgspec

from common.clients.controller import FETCH_CHUNK, ControllerClient
from common.exit_codes import NO_ROUTER, OK
from common.records import DecisionRecord, Explanation
from common.shell import Inbox, NoRouter, Shell, Stopped, configure_logging, no_router_message
from common.zenoh_conf import ZenohOptions, add_zenoh_arguments
from services.why.core import WhyCore
from services.why.index import WINDOW, DecisionIndex
from services.why.profile import PROFILES

log = logging.getLogger("whynav.why")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_zenoh_arguments(parser, service=True)
    parser.add_argument("--profile", default="paper", choices=PROFILES,
                        help="the profile of the published explanations")  # fmt: skip
    parser.add_argument("--run-dir", default="runs/why",
                        help="where the explanations of each run are kept")  # fmt: skip
    parser.add_argument(
        "--window", type=int, default=WINDOW, metavar="N",
        help="decisions held in memory; older ones are served from the controller's log",
    )  # fmt: skip
    parser.add_argument(
        "--catch-up-wait", type=float, default=5.0, metavar="S",
        help="at start, how long to wait for the controller to fetch what was missed",
    )  # fmt: skip


#: Decisions waiting to be explained at most (beyond it they are dropped and fetched again
#: from the controller's log as a gap).
INBOX_CAPACITY = 5_000
#: Gaps waiting to be filled at most.
GAPS_CAPACITY = 1_000
#: After this long without a gap to fill, the controller's log is checked anyway (s).
IDLE_CHECK = 5.0


def catch_up(
    index: DecisionIndex,
    controller: ControllerClient,
    run: str,
    first: int,
    last: int,
    publish: Callable[[Explanation], None],
) -> int:
    """Fetch, explain and publish the decisions first..last of `run` that the index lacks
    (as many as its window holds: the newest)."""
    missing = index.missing(run, first, last)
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
            index = DecisionIndex(profile=args.profile, capacity=args.window,
                                  folder=Path(args.run_dir))  # fmt: skip
            try:
                serve(shell, index, args.catch_up_wait)
            finally:
                index.close()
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
    core = WhyCore(index, controller.evaluate, controller.fetch)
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

    def ask_the_log() -> None:
        """Everything the controller's log has that is not explained yet (what was published
        while this service, or the router, was away and nothing newer has shown the gap)."""
        info = controller.run()
        if info is not None and info.decisions:
            index.adopt(info.run)
            gaps.offer((info.run, 1, info.decisions))

    def fill_gaps() -> None:
        if shell.wait_for("controller", catch_up_wait, what="the controller"):
            ask_the_log()
        while not shell.stop.is_set():
            gap = gaps.get(IDLE_CHECK)
            if gap is None:  # quiet for a while: make sure nothing was missed
                if shell.alive("controller"):
                    ask_the_log()
                continue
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
