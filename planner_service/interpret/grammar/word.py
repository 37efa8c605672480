"""A word of a mission: as typed, normalised, and what the lexicon says it is."""

from __future__ import annotations

from dataclasses import dataclass, field

from .lexicon import C

__all__ = ["Word"]


@dataclass(eq=False, slots=True)  # compared by identity: two "the" are two words
class Word:
    text: str                     # as typed
    norm: str                     # lower case, normalised
    concept: C
    value: object = None
    start: int = 0                # character span in the mission
    end: int = 0
    kind: str = "word"            # word | number | cell | quote | mark | sign ("<=")
    read_as: str | None = None    # the lexicon word a typo was read as
    said: str | None = None       # the letters a spoken name stands for ("el": L)
    upper: bool = False           # typed in capitals
    used: bool = False
    pos: int = 0                  # index in the mission's words
    is_mark: bool = field(init=False)    # a punctuation mark
    is_letter: bool = field(init=False)  # a lone letter ("L", "a")

    def __post_init__(self) -> None:
        self.is_mark = self.kind == "mark"
        self.is_letter = self.kind == "word" and len(self.norm) == 1 and self.norm.isalpha()
