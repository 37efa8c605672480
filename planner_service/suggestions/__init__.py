"""Suggestions with a refusal: when a mission cannot be done in this world, the nearest missions
that can (each planned before it is offered, with the words that say it) and what the world lacks.

Lippi's framework suggests the missing capabilities when no plan exists (seed 000); a person at a
chat box wants the next step as well: "I can build it with the left column in red and the rest in
blue; or add 1 more red block to the stock".

- `relaxations.py`: one change to the spec each, least change first, led by what the explanation
  blames (grounding's checks, CP-SAT's assumption core);
- `wording.py`: a spec said in the words the offline grammar reads, and the check that it reads back;
- `additions.py`: what the world lacks, as facts for the operator;
- `search.py`: the search, within the mission's time limit plus one second;
- `suggestion.py`: the result, `{"change", "mission"}` in the contract (`error.suggestions`).
"""

from .additions import additions, agent_words, blocks_words, reach_words
from .search import MAX_RELAXATIONS, SUGGESTED_KINDS, Planner, suggest
from .suggestion import Suggestion, SuggestionKind
from .wording import mission_text, reads_back

__all__ = [
    "MAX_RELAXATIONS",
    "SUGGESTED_KINDS",
    "Planner",
    "Suggestion",
    "SuggestionKind",
    "additions",
    "agent_words",
    "blocks_words",
    "mission_text",
    "reach_words",
    "reads_back",
    "suggest",
]
