"""Who may write what on the bus: Zenoh access rules generated from the world.

With a users file (credentials.py) the router knows who each session is; these rules then decide
what it may do, and deny everything else (docs/protocol.md, "Who may write what"):

- everyone with credentials may subscribe, query and watch liveliness on `tessera/**`, and is
  delivered what they subscribed to;
- `planner` writes the tasks (`tessera/agents/*/tasks`) and the plans
  (`tessera/missions/*/plan`), serves the layout and holds `tessera/planner/alive`;
- each agent writes only its own: events on `tessera/missions/*/events/{agent}`, its state, its
  liveliness token, and the answers of its profile, estimate and progress queryables;
- agents write the poses of the blocks they can move, the world's blocks within their reach, under
  their own id only (`tessera/world/blocks/{block}/{agent}`, protocol 5), and on the bare key of
  protocol 4 (`tessera/world/blocks/{block}`), which names no sender: the planner takes a pose there
  as a claim to confirm, never outright;
- `observer` (the table's sensing) writes the pose of any block of the world under its own id
  (`tessera/world/blocks/{block}/observer`) and answers `tessera/world/sensing` with the whole table;
- each agent writes its own safety pose (`tessera/agents/{agent}/pose`); `safety` (the safety
  monitor, docs/safety.md) writes the arms' commands (`tessera/safety/{arm}/command`, for each arm
  of the world), holds `tessera/safety/alive` and answers `tessera/safety/summary`;
- the routers of a mesh (`mesh`: each one's user and password from the users file; `tessera router
  --connect --zenoh-user`) pass everything on `tessera/**` both ways: a link carries every user's
  messages, each already held to that user's rules by the router it joined. A link a router
  opened signs in at the other end under its user; at its own end it has no user (Zenoh's usrpwd
  authenticates the side that connects), so it is known there by the other router's zid, which
  `router_zid` derives from that router's name and password: only who knows the password can
  claim it.

Nobody writes a pose for a block the world does not have. The rules are fixed when the router
starts, so a block key cannot follow which agent a mission gives the block to: the dispatcher
checks that per task, for events (the agent in the key and in the event must be the task's).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from typing import Any

from .errors import CredentialsError
from .protocol import Keys, WorldLayout

__all__ = ["OBSERVER", "PLANNER", "SAFETY", "access_control", "router_zid", "users_of"]

PLANNER = "planner"
OBSERVER = "observer"
SAFETY = Keys.SAFETY

_READ = ["declare_subscriber", "declare_liveliness_subscriber", "liveliness_query", "query"]
_DELIVERED = ["put", "delete", "reply", "liveliness_token", "declare_queryable"]


def users_of(layout: WorldLayout) -> list[str]:
    """Every user the rules know: the planner, the observer, the safety monitor and each agent of the world."""
    agents = [a.id for a in layout.agents]
    if clash := sorted({PLANNER, OBSERVER, SAFETY} & set(agents)):
        raise CredentialsError(f"an agent cannot be called {' or '.join(clash)}: that user has its own rights")
    return [PLANNER, OBSERVER, SAFETY, *agents]


def _rule(rule_id: str, messages: list[str], keys: list[str], flows: tuple[str, ...] = ("ingress",)) -> dict[str, Any]:
    return {"id": rule_id, "messages": messages, "flows": list(flows), "permission": "allow", "key_exprs": keys}


def _writes(user: str, puts: list[str], tokens: list[str] | None = None, serves: list[str] | None = None) -> list[dict]:
    rules = [_rule(f"{user}-puts", ["put"], puts)] if puts else []
    if tokens:
        rules.append(_rule(f"{user}-presence", ["liveliness_token"], tokens))
    if serves:
        rules.append(_rule(f"{user}-answers", ["declare_queryable", "reply"], serves))
    return rules


_EVERYTHING = sorted({*_READ, *_DELIVERED})


def router_zid(user: str, password: str) -> str:
    """The Zenoh id of the mesh's router `user`: 16 bytes of a hash of its name and password (hex,
    without the leading zeros Zenoh refuses in an id)."""
    return hashlib.sha256(f"tessera-router\0{user}\0{password}".encode()).hexdigest().lstrip("0")[:32]


def access_control(layout: WorldLayout, mesh: Mapping[str, str] | None = None) -> dict[str, Any]:
    """The `access_control` section of a router's Zenoh config for this world: default deny.
    `mesh`: the users and passwords of the mesh's routers."""
    everyone = users_of(layout)
    mesh_users = sorted(mesh or {})
    if clash := sorted(set(mesh_users) & set(everyone)):
        raise CredentialsError(f"a router of the mesh cannot sign in as {', '.join(clash)}: that user has its own rights")
    blocks = [b.id for b in layout.blocks]
    per_user: dict[str, list[dict]] = {
        PLANNER: _writes(PLANNER, [Keys.tasks("*"), Keys.tasks("*", "*"), "tessera/missions/*/plan"],
                         tokens=[Keys.PLANNER_ALIVE], serves=[Keys.LAYOUT]),
        OBSERVER: _writes(OBSERVER, [Keys.block(b, OBSERVER) for b in blocks], serves=[Keys.SENSING]),
        SAFETY: _writes(SAFETY, [Keys.safety_command(a.id) for a in layout.agents if a.kind == "manipulator"],
                        tokens=[Keys.SAFETY_ALIVE], serves=[Keys.SAFETY_SUMMARY]),
    }
    for agent in layout.agents:
        movable = [b.id for b in layout.blocks if math.dist(agent.base_m, b.position_m) <= agent.reach_m + 1e-9]
        per_user[agent.id] = _writes(
            agent.id,
            [Keys.events("*", agent.id), Keys.state(agent.id), Keys.pose(agent.id), *(Keys.block(b, agent.id) for b in movable),
             *(Keys.block(b) for b in movable)],  # protocol 4's bare key: heard only as an unconfirmed claim
            tokens=[Keys.alive(agent.id), Keys.alive(agent.id, "*")],  # protocol 3's bare token, 4's per session
            serves=[Keys.profile(agent.id), Keys.estimate(agent.id), Keys.progress(agent.id)],
        )
    shared = [_rule("everyone-reads", _READ, ["tessera/**"], ("ingress", "egress")),
              _rule("everyone-is-delivered", _DELIVERED, ["tessera/**"], ("egress",))]
    config = {
        "enabled": True,
        "default_permission": "deny",
        "rules": shared + [rule for rules in per_user.values() for rule in rules],
        "subjects": [{"id": "everyone", "usernames": everyone}]
                    + [{"id": f"user:{u}", "usernames": [u]} for u in everyone],
        "policies": [{"id": "everyone", "rules": [r["id"] for r in shared], "subjects": ["everyone"]}]
                    + [{"id": f"user:{u}", "rules": [r["id"] for r in rules], "subjects": [f"user:{u}"]}
                       for u, rules in per_user.items()],
    }
    if mesh_users:
        config["rules"].append(_rule("mesh-links", _EVERYTHING, ["tessera/**"], ("ingress", "egress")))
        config["subjects"] += [{"id": "mesh", "usernames": mesh_users},
                               {"id": "mesh-opened", "zids": [router_zid(u, (mesh or {})[u]) for u in mesh_users]}]
        config["policies"].append({"id": "mesh", "rules": ["mesh-links"], "subjects": ["mesh", "mesh-opened"]})
    return config
