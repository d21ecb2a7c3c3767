"""`whynav keys`: every key of a robot and what travels on it, like `ros2 topic list -v`."""

from __future__ import annotations

import argparse
import json

from common.exit_codes import OK
from common.keys import DEFAULT_ROBOT, Keys, key_table
from common.zenoh_conf import robot_name


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--robot", default=DEFAULT_ROBOT, type=robot_name, help="robot name, the key prefix"
    )
    parser.add_argument("--json", action="store_true", help="one JSON object a key")


def main(args: argparse.Namespace) -> int:
    keys = Keys(args.robot)
    rows = key_table()
    if args.json:
        for row in rows:
            print(json.dumps({**row.__dict__, "key": keys.full(row.key)}))
        return OK
    width = max(len(keys.full(r.key)) for r in rows)
    for row in rows:
        record = f" [{row.record}]" if row.record else ""
        print(f"{keys.full(row.key):{width}s}  {row.kind:10s} {row.service}{record}")
        print(f"{'':{width}s}  {row.what}")
    return OK
