"""The original node's published text: all answers of one decision as one string
(docs/why.md §10)."""

from __future__ import annotations

from services.why.answers import Explained


def published_text(explained: Explained, vetoed: set[str] | dict[str, str]) -> str:
    """Tier 3: why, blank line, how sure, blank line, veto lines, blank line, other lines.
    Tier 1 and the only-pause case: every answer on a line of its own."""
    lines = explained.why_not
    if explained.branch == "tier3":
        vetoes = "".join(f"{x.text}\n" for x in lines if x.action in vetoed)
        others = "".join(f"{x.text}\n" for x in lines if x.action not in vetoed)
        return f"{explained.why}\n\n{explained.confidence}\n\n{vetoes}\n{others}"
    body = "".join(f"{x.text}\n" for x in lines)
    return f"{explained.why}\n{explained.confidence}\n{body}"
