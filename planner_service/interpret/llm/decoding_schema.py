"""The MissionSpec schema as the grammar of a local constrained decoder (llama.cpp).

llama.cpp compiles a JSON schema into a grammar that every sampled token must follow. Two things
about that grammar matter for a small model, measured with SmolLM2-135M (bench/results/local_llm.md):

- The strict form the other adapters send (strict_schema.py: every property required, optional ones
  nullable) forces the model to write every field of every object; the first answer to "Build the
  letter L" filled `blocks` with made-up selectors until the 512-token limit cut it off. Here
  optional properties stay optional, so the model can stop after the goal, as the few-shot examples
  (compact, defaults left out) show it doing.
- Nothing in a plain schema bounds a string or an array, and llama.cpp's converter ignores an
  integer's minimum and maximum: a grammar then admits answers as long as `max_tokens` allows
  ("index": 13897456). So strings and arrays get lengths, and a small bounded integer becomes the
  list of its values.

- A rule names its agent by id or by kind, exactly one of the two (spec.py's `_WhoRule`); the schema
  cannot say so, and the model's most common first mistake on the public corpus was to give both or
  neither, which no repair round fixed. Such an object becomes two alternatives, one with each.

pydantic still validates the answer in full: this only keeps the decoder within reach of it.
"""

from __future__ import annotations

import copy
from typing import Any

from .strict_schema import spell_out_literal_keys

__all__ = ["decoding_schema"]

MAX_STRING = 200  # characters: a rule's `source`, a question back, an unsupported message (prompts/examples.json's longest: 134)
MAX_ITEMS = 6  # rules, colours, selector parts, ignored words
MAX_CELLS = 64  # explicit cells of a goal or a selector
MAX_ENUM_INTEGERS = 65  # a bounded integer with at most this many values is spelled out
_DROPPED = ("title", "default", "description", "discriminator", "examples")
_EXACTLY_ONE = ("agent", "agent_kind")  # spec.py: _WhoRule._one_who


def decoding_schema(schema: dict[str, Any]) -> dict[str, Any]:
    """`schema` (a pydantic model_json_schema) made into a bounded grammar; the input is left as it is."""
    schema = copy.deepcopy(schema)
    defs = schema.pop("$defs", {})
    out = _node(schema, "")
    if defs:
        out["$defs"] = {name: _node(d, name) for name, d in defs.items()}
    return out


def _with_only(node: dict[str, Any], keep: str, name: str) -> dict[str, Any]:
    """The object with `keep` required and not null, and the others of _EXACTLY_ONE left out."""
    variant = copy.deepcopy(node)
    for other in _EXACTLY_ONE:
        if other != keep:
            variant["properties"].pop(other)
    kept = variant["properties"][keep]
    options = [o for o in kept.get("anyOf", [kept]) if o.get("type") != "null"]
    variant["properties"][keep] = options[0] if len(options) == 1 else {"anyOf": options}
    variant["required"] = [*variant.get("required", []), keep]
    variant["required"] = [r for r in variant["required"] if r in variant["properties"]]
    return _node(variant, name)


def _node(node: Any, name: str) -> Any:
    if isinstance(node, list):
        return [_node(n, name) for n in node]
    if not isinstance(node, dict):
        return node
    node = {k: v for k, v in node.items() if k not in _DROPPED}
    if spell_out_literal_keys(node):
        node["additionalProperties"] = False
    for key in ("anyOf", "oneOf", "allOf", "prefixItems"):
        if key in node:
            node[key] = [_node(n, name) for n in node[key]]
    for key in ("items", "additionalProperties"):
        if isinstance(node.get(key), dict):
            node[key] = _node(node[key], name)
    if "properties" in node and all(k in node["properties"] for k in _EXACTLY_ONE):
        return {"anyOf": [_with_only(node, keep, name) for keep in _EXACTLY_ONE]}
    if "properties" in node:
        # A tag (a rule's or a goal's `type`, a one-value literal with a default) must be written:
        # the discriminated unions of MissionSpec read it.
        # (Not `schema_version`: forced first, it opened every answer unlike the examples, and the model
        # closed the object right after it.)
        tags = [k for k, v in node["properties"].items() if isinstance(v, dict) and "const" in v and k != "schema_version"]
        node["required"] = [*node.get("required", []), *(t for t in tags if t not in node.get("required", []))]
        # Tags first: llama.cpp writes required properties in the order given, and every example
        # answer opens with its "type".
        ordered = sorted(node["properties"].items(), key=lambda kv: kv[0] not in tags)
        node["properties"] = {k: _node(v, k) for k, v in ordered}
        node.setdefault("additionalProperties", False)
    kind = node.get("type")
    if kind == "integer" and "minimum" in node and "maximum" in node \
            and node["maximum"] - node["minimum"] < MAX_ENUM_INTEGERS:
        return {"enum": list(range(node["minimum"], node["maximum"] + 1))}
    if kind == "string" and "enum" not in node and "const" not in node and "pattern" not in node:
        node.setdefault("maxLength", MAX_STRING)
    if kind == "array" and "prefixItems" not in node:
        node.setdefault("maxItems", MAX_CELLS if name == "cells" else MAX_ITEMS)
    return node
