"""`whynav ask`: the explain query from the terminal, or `--follow` every explanation."""

from __future__ import annotations

import argparse
import json
import queue
import sys
import time

import msgspec

from common.keys import Keys
from common.records import Explanation
from common.service import open_session
from common.zenoh_conf import add_zenoh_arguments, router_of, session_config

#: Seconds between questions while no Why service answers yet.
ASK_AGAIN = 0.2
QUESTIONS = {"why": "why", "why-not": "why_not", "confidence": "confidence",
             "what-if": "what_if", "all": "all"}  # fmt: skip


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("question", nargs="?", choices=list(QUESTIONS), default="all")
    parser.add_argument("alternative", nargs="?", help="for why-not: an action or a phrase")
    parser.add_argument("--decision", default="latest", help="a decision id (default: latest)")
    parser.add_argument("--x", type=float)
    parser.add_argument("--y", type=float)
    parser.add_argument("--theta", type=float, default=0.0)
    parser.add_argument("--target", nargs=2, type=float, metavar=("X", "Y"))
    parser.add_argument("--profile", default="paper", choices=("paper", "semaforr-2021"))
    parser.add_argument("--json", action="store_true", help="print the whole JSON reply")
    parser.add_argument("--follow", action="store_true", help="print every explanation as it comes")
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for Why")
    add_zenoh_arguments(parser)


def _selector(args: argparse.Namespace, keys: Keys) -> str:
    params = [f"question={QUESTIONS[args.question]}", f"profile={args.profile}", "format=json"]
    if args.question == "what-if":
        if args.x is None or args.y is None:
            raise SystemExit("whynav ask what-if: give --x and --y (and --theta)")
        params += [f"x={args.x}", f"y={args.y}", f"theta={args.theta}"]
        if args.target:
            params.append(f"target={args.target[0]},{args.target[1]}")
    else:
        params.append(f"decision={args.decision}")
    if args.alternative:
        params.append(f"alternative={args.alternative}")
    return f"{keys.why_explain}?{';'.join(params)}"


def _show(explanation: Explanation, as_json: bool) -> None:
    if as_json:
        print(msgspec.json.encode(explanation).decode(), flush=True)
        return
    a = explanation.answers
    head = f"decision {explanation.decision}" if explanation.decision else "what if"
    print(f"[{head}, {explanation.tier}]")
    for label, text in (("why", a.why), ("what if", a.what_if), ("how sure", a.confidence)):
        if text:
            print(f"  {label}: {text}")
    for line in a.why_not or ():
        print(f"  why not {line.action}: {line.text}")
    sys.stdout.flush()


def main(args: argparse.Namespace) -> int:
    keys = Keys(args.robot)
    session = open_session(session_config(args))
    try:
        if args.follow:
            inbox: queue.Queue[bytes] = queue.Queue()
            subscriber = session.declare_subscriber(
                keys.why_explanation, lambda s: inbox.put(s.payload.to_bytes())
            )
            print(f"whynav ask: following {keys.why_explanation} (Ctrl-C to stop)", file=sys.stderr)
            decoder = msgspec.msgpack.Decoder(Explanation)
            try:
                while True:
                    _show(decoder.decode(inbox.get()), args.json)
            except KeyboardInterrupt:
                return 0
            finally:
                subscriber.undeclare()
        # Ask until Why answers or the time is up; a role allowed only to ask (a companion)
        # cannot see liveliness tokens, so the question itself is the presence check.
        deadline = time.monotonic() + args.timeout
        while True:
            for reply in session.get(_selector(args, keys), timeout=args.timeout + 10):
                if reply.ok is not None:
                    payload = reply.ok.payload.to_bytes()
                    _show(msgspec.json.decode(payload, type=Explanation), args.json)
                    return 0
                if reply.err is not None:
                    error = json.loads(reply.err.payload.to_bytes())
                    message = f"{error.get('error')}: {error.get('message')}"
                    print(f"whynav ask: {message}", file=sys.stderr)
                    return 1
            if time.monotonic() >= deadline:
                print(f"whynav ask: no Why service answered at {keys.why_explain} "
                      f"(router {router_of(args)}); is deploy/up.sh running?",
                      file=sys.stderr)  # fmt: skip
                return 2
            time.sleep(ASK_AGAIN)
    finally:
        session.close()
