"""Our Coleman-Liau against a pinned textstat, with the known differences stated.

textstat 0.7.13 differs in three ways: its coefficient is 0.058 (ours 0.0588, the published
one); its "letters" are every non-space character left after removing punctuation, digits
included (ours: alphabetic characters only); and it does not count sentences of two words or
fewer. On the robot's explanations (no digits, no two-word sentences) the counts agree exactly,
so the two indices differ by 0.0008 L only."""

from __future__ import annotations

import pytest
import textstat

from services.experiment.readability import coleman_liau, counts

EXPLANATIONS = [
    "Although I don't want to go somewhere I've been, I decided to move forward a lot because "
    "I want to get close to our target.",
    "I'm not sure about my decision because my reasons conflict. I don't really want to do this "
    "more than anything else.",
    "I thought about moving forward a bit because it would let us go somewhere new, but I felt "
    "slightly more strongly about moving forward a lot since it lets us get closer to our target.",
    "I could see our target and moving far forward would get us closer to it.",
    "Highly confident, since our target is in sensor range and this would get us closer to it.",
    "I decided not to turn hard left because the wall was in the way.",
]


def test_the_counting_rules() -> None:
    assert counts("I don't know. Well-travelled areas!") == (27, 5, 2)
    assert counts("") == (0, 0, 0)
    assert coleman_liau("") == 0.0
    assert counts("Wait 3 m... then go") == (11, 5, 1)  # "3" is a word, not a letter


@pytest.mark.parametrize("text", EXPLANATIONS)
def test_against_textstat(text: str) -> None:
    letters, words, sentences = counts(text)
    assert letters == textstat.letter_count(text)
    assert words == textstat.lexicon_count(text)
    assert sentences == textstat.sentence_count(text)
    theirs = textstat.coleman_liau_index(text)  # rounded to 2 places, coefficient 0.058
    letters_per_100 = 100.0 * letters / words
    assert coleman_liau(text) - 0.0008 * letters_per_100 == pytest.approx(theirs, abs=0.006)


def test_the_papers_sentence_reads_near_the_papers_level() -> None:
    grades = [coleman_liau(t) for t in EXPLANATIONS]
    assert 2.0 < sum(grades) / len(grades) < 10.0
