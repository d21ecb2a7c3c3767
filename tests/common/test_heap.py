"""keep_start_up, in a process of its own (freezing is for the life of a process)."""

from __future__ import annotations

import subprocess
import sys

PROBE = """
import gc
import weakref
from common.heap import keep_start_up
class Node:
    pass
made = [[i] for i in range(5000)]  # made at start-up: kept
node = Node()
node.me = node
gone = weakref.ref(node)
del node  # garbage already: collected, not kept for ever
before = gc.get_freeze_count()
keep_start_up()
after = gc.get_freeze_count()
tracked = len(gc.get_objects())
print(before, after, tracked, gone() is None)
"""


def test_what_is_made_to_start_leaves_the_collections_and_garbage_is_not_kept() -> None:
    out = subprocess.run(
        [sys.executable, "-c", PROBE], capture_output=True, text=True, check=True, timeout=60
    ).stdout.split()
    before, after, tracked = map(int, out[:3])
    assert out[3] == "True"
    assert before == 0 and after >= 5000
    assert tracked < 100  # later collections walk only what came after
