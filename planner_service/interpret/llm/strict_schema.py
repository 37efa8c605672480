"""A JSON schema rewritten into the subset that strict structured output accepts.

OpenAI's strict mode rejects a schema unless every object is closed (`additionalProperties: false`)
and lists every property as required, and it refuses `oneOf`, discriminators, defaults and tuple
schemas. The grammar compilers behind vLLM, llama.cpp, LM Studio and Ollama handle that same
subset best, so both adapters send this form.

Optional properties become required but nullable; `answers.drop_nulls` turns those nulls back into
"not given" before validation, so one MissionSpec accepts both the strict and the plain form.
Constraints strict mode cannot enforce (string lengths, key names) move into the description;
pydantic still enforces them, and the repair loop reports them.
"""

from __future__ import annotations

import copy
import json
from typing import Any

__all__ = ["spell_out_literal_keys", "strict_schema"]

# Keywords strict mode refuses; kept as words in the description so the model still sees them.
_MOVED_TO_DESCRIPTION = (
    "default",
    "minLength",
    "maxLength",
    "patternProperties",
    "minProperties",
    "maxProperties",
    "uniqueItems",
    "contains",
)
_DROPPED = ("title", "discriminator", "$schema")
_NULL = {"type": "null"}


def strict_schema(schema: dict[str, Any]) -> dict[str, Any]:
    """The strict form of `schema` (a pydantic model_json_schema); the input is left untouched."""
    schema = copy.deepcopy(schema)
    defs = schema.pop("$defs", None)
    result = _node(schema)
    if defs:
        result["$defs"] = {name: _node(d) for name, d in defs.items()}
    return result


def spell_out_literal_keys(node: dict[str, Any]) -> bool:
    """dict[Literal[...], T] (MissionSpec.team) is an open object keyed by names, which neither strict
    mode nor llama.cpp's converter takes: make it an object of those properties (in place). Whether
    it was one."""
    names = node.get("propertyNames", {}).get("enum")
    if not (node.get("type") == "object" and names and isinstance(node.get("additionalProperties"), dict)):
        return False
    value = node.pop("additionalProperties")
    node.pop("propertyNames")
    node["properties"] = {name: copy.deepcopy(value) for name in names}
    return True


def _allows_null(node: dict[str, Any]) -> bool:
    if node.get("type") == "null" or (isinstance(node.get("type"), list) and "null" in node["type"]):
        return True
    return any(_allows_null(option) for option in node.get("anyOf", []))


def _nullable(node: dict[str, Any]) -> dict[str, Any]:
    if _allows_null(node):
        return node
    if set(node) <= {"anyOf", "description"}:
        return {**node, "anyOf": [*node["anyOf"], dict(_NULL)]}
    description = node.pop("description", None)
    wrapped: dict[str, Any] = {"anyOf": [node, dict(_NULL)]}
    if description:
        wrapped["description"] = description
    return wrapped


def _node(node: Any) -> Any:
    if isinstance(node, list):
        return [_node(n) for n in node]
    if not isinstance(node, dict):
        return node
    node = {k: v for k, v in node.items() if k not in _DROPPED}

    if spell_out_literal_keys(node):
        node["required"] = []

    notes = []
    for key in _MOVED_TO_DESCRIPTION:
        if key in node:
            value = node.pop(key)
            if not (key == "default" and (value is None or value == node.get("const", ...))):
                notes.append(f"{key} {json.dumps(value)}")
    if "const" in node:
        node["enum"] = [node.pop("const")]
    if "oneOf" in node:
        node["anyOf"] = node.pop("oneOf")
    if "prefixItems" in node:
        items = node.pop("prefixItems")
        node["items"] = items[0] if all(i == items[0] for i in items) else {"anyOf": items}

    for key in ("items", "additionalProperties", "not"):
        if isinstance(node.get(key), dict):
            node[key] = _node(node[key])
    for key in ("anyOf", "allOf"):
        if key in node:
            node[key] = [_node(n) for n in node[key]]
    if "anyOf" in node:
        # anyOf inside anyOf (a union that is also optional) reads better, and compiles smaller, flat.
        flat: list[Any] = []
        for option in node["anyOf"]:
            flat += option["anyOf"] if isinstance(option, dict) and set(option) == {"anyOf"} else [option]
        node["anyOf"] = flat

    if node.get("type") == "object":
        properties = node.get("properties", {})
        # A tag (a one-value literal, like a rule's `type`) stays required and non-null: the
        # discriminated unions of MissionSpec need it, and a model cannot get it wrong.
        required = set(node.get("required", [])) | {n for n, p in properties.items() if "const" in p}
        node["properties"] = {
            name: _node(p) if name in required else _nullable(_node(p)) for name, p in properties.items()
        }
        node["required"] = list(properties)
        node["additionalProperties"] = False

    if notes:
        text = "; ".join(notes)
        node["description"] = f"{node['description']} ({text})" if node.get("description") else text
    # Strict mode takes no siblings beside a $ref, but does beside an anyOf.
    if "$ref" in node and len(node) > 1:
        node["anyOf"] = [{"$ref": node.pop("$ref")}]
    return node
