"""Coleman-Liau readability (Coleman & Liau 1975), with counting rules of our own:

* a word is a whitespace-separated token holding at least one letter or digit
  ("don't" and "well-travelled" are one word each);
* letters are alphabetic characters only (digits, apostrophes and punctuation do not count);
* a sentence ends at each run of ".", "!" or "?" that follows a word (at least one per text).

CLI = 0.0588 L - 0.296 S - 15.8, with L letters and S sentences per 100 words.
"""

from __future__ import annotations

import re

_SENTENCE_END = re.compile(r"[\w)'\"][.!?]+")


def counts(text: str) -> tuple[int, int, int]:
    """(letters, words, sentences) of a text."""
    words = [t for t in text.split() if any(c.isalnum() for c in t)]
    letters = sum(c.isalpha() for c in text)
    sentences = max(1, len(_SENTENCE_END.findall(text))) if words else 0
    return letters, len(words), sentences


def coleman_liau(text: str) -> float:
    """The grade level of a text (0.0 for a text without words)."""
    letters, words, sentences = counts(text)
    if words == 0:
        return 0.0
    return 0.0588 * (100.0 * letters / words) - 0.296 * (100.0 * sentences / words) - 15.8
