"""What a process made to start (modules, the world, the simulator's bodies, the profile)
kept out of the garbage collector's way: a full collection walks every tracked object,
about 0.5 us each here, and a service's imports alone are some 80,000 of them, so each full
collection stalled the decision it fell in by 50-100 ms."""

from __future__ import annotations

import gc


def keep_start_up() -> None:
    """Collect once, then move every object that is left to the collector's permanent
    generation (gc.freeze): later collections walk only what was made since."""
    gc.collect()
    gc.freeze()
