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
    settle: bool = False,
) -> int:
    """Fetch, explain and publish the decisions first..last of `run` that the index lacks;
    with `settle`, every one of them, so that the controller's log replaces any record held
    under the same id with other content (a forged or broken one)."""
    wanted = list(range(first, last + 1)) if settle else index.missing(run, first, last)
    added = 0
    for start in range(0, len(wanted), FETCH_CHUNK):
        chunk = wanted[start : start + FETCH_CHUNK]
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
    gaps: Inbox[tuple[str, int, int, bool]] = Inbox("why-gaps", GAPS_CAPACITY)

    def publish(explanation: Explanation) -> None:
        publisher.put(encoder.encode(explanation))

    checked: dict[str, bool] = {}  # run -> whether the controller said it is its own

    def current_run(run: str) -> bool:
        """Whether the controller (its liveliness and `controller/run`) says `run` is its
        current run; remembered, so a flood of forged runs costs one question each."""
        if run not in checked:
            info = controller.run() if shell.alive("controller") else None
            checked[run] = info is not None and info.run == run
            while len(checked) > 1000:
                del checked[next(iter(checked))]
        return checked[run]

    def explain_live() -> None:
        requested = 0  # gaps are asked for once up to this id
        while (item := inbox.take(shell.stop)) is not None:
            try:
                record = decoder.decode(item[1])
            except (msgspec.DecodeError, msgspec.ValidationError) as e:
                log.warning("ignored a bad decision message: %s", str(e)[:200])
                continue
            offer = index.offer(record)
            if offer.verdict == "other_run":
                if not current_run(record.run):
                    log.warning("refused decision %d of run %s: not the controller's current run",
                                record.decision, record.run[:40])  # fmt: skip
                    continue
                index.adopt(record.run)
                requested = 0
                offer = index.offer(record)
            if offer.explanation is not None:
                publish(offer.explanation)
            elif offer.verdict == "conflict":
                log.warning("decision %d was heard twice with different content; the "
                            "controller's log decides", record.decision)  # fmt: skip
                gaps.offer((record.run, offer.first, offer.last, True))
            elif offer.verdict == "gap" and offer.last > requested:
                gaps.offer((record.run, max(offer.first, requested + 1), offer.last, False))
                requested = offer.last

    def ask_the_log() -> None:
        """Everything the controller's log has that is not explained yet (what was published
        while this service, or the router, was away and nothing newer has shown the gap)."""
        info = controller.run()
        if info is not None and info.decisions:
            index.adopt(info.run)
            gaps.offer((info.run, 1, info.decisions, False))

    def fill_gaps() -> None:
        if shell.wait_for("controller", catch_up_wait, what="the controller"):
            ask_the_log()
        while not shell.stop.is_set():
            gap = gaps.get(IDLE_CHECK)
            if gap is None:  # quiet for a while: make sure nothing was missed
                if shell.alive("controller"):
                    ask_the_log()
                continue
            run, first, last, settle = gap
            filled = catch_up(index, controller, run, first, last, publish, settle)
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
