"""`tessera agents show|reset|forget ID --db PATH`: an agent of the world with what a service's
database learned of it and the preferences it holds (service/people.py: the same view as
`GET /v1/agents/{id}`); that learning forgotten, so that the agent books with the world's model
again (reset); or the person's preferences withdrawn, all or `--preference N` (forget, as
`DELETE /v1/agents/{id}/preferences[/{N}]`)."""

from __future__ import annotations

import argparse
import math

from rich.console import Console

from .options import open_service_store, world
from .output import EXIT_OK, emit_json

__all__ = ["run"]


def run(args: argparse.Namespace, console: Console) -> int:
    from planner_service.errors import WorldError
    from planner_service.service.people import agent_view
    from planner_service.service.preferences import withdraw

    the_world = world(args)
    where = args.db or args.settings.store_location()
    if the_world.agent(args.agent_id) is None:
        raise WorldError(f"no agent {args.agent_id} in the world (its agents: {', '.join(a.id for a in the_world.agents)})")
    if args.action == "forget" and the_world.agent(args.agent_id).kind != "human":
        raise WorldError(f"{args.agent_id} is an arm: only people have preferences")
    if args.preference is not None and args.action != "forget":
        raise WorldError("--preference goes with forget")
    store = open_service_store(where)
    try:
        if args.action == "reset":
            forgot = store.reset_durations(args.agent_id)
        if args.action == "forget":
            gone = withdraw(store, args.agent_id, ids=None if args.preference is None else [args.preference])
        view = agent_view(the_world, store, args.agent_id)
    finally:
        store.close()
    assert view is not None  # the agent is in the world (checked above)
    if args.action == "forget":
        if args.json:
            emit_json({"withdrawn": [p.to_json() for p in gone], "agent": view})
        elif gone:
            console.print(f"{args.agent_id}: withdrew " + "; ".join(f"#{p.id} {p.means()}" for p in gone))
        else:
            console.print(f"{args.agent_id}: no preference {'#' + str(args.preference) + ' ' if args.preference else ''}"
                          "that holds to withdraw")
        return EXIT_OK
    if args.action == "reset":
        if args.json:
            emit_json({"reset": args.agent_id, "observations_forgotten": forgot, "agent": view})
        else:
            console.print(f"{args.agent_id}: forgot {forgot} observed task{'s' if forgot != 1 else ''}; its tasks book with the world's model again")
        return EXIT_OK
    if args.json:
        emit_json(view)
    else:
        console.print(_words(view))
    return EXIT_OK


def _words(view: dict) -> str:
    model = view["model"]
    lines = [f"{view['id']} ({view['kind']})"]
    if model["posterior"] is None:
        lines.append(f"  durations: {model['kind']}")
    else:
        prior, post = model["prior"], model["posterior"]
        lines.append(f"  durations: {model['kind']}")
        lines.append(f"  observed tasks: {model['observations']}")
        lines.append(f"  pace (median over the world's mean): {model['pace']:.2f}x  (prior {math.exp(prior['mu']):.2f}x)")
        spread = math.sqrt(post["beta"] / (post["alpha"] - 1)) if post["alpha"] > 1 else math.inf
        lines.append(f"  spread (sigma of log-duration): {spread:.3f}")
        fatigue = model.get("fatigue")
        if fatigue:
            lines.append(f"  fatigue: {fatigue['rate_per_min']:+.1%} log-pace per minute of work (sd {fatigue['rate_sd_per_min']:.1%}; "
                         f"prior {fatigue['prior_rate_per_min']:.2%} +- {fatigue['prior_rate_sd_per_min']:.0%}), recovering at rest")
        booked = model["booked_factor"]
        lines.append(
            f"  booked at p_min {model['p_min']:g}: "
            + (f"{booked:.2f}x the world's mean" if booked is not None else "the world's model (nothing observed)")
        )
    prefs = view["preferences"]
    lines.append("  preferences: " + ("; ".join(f"#{p['id']} {p['means']} ({p['scope_words']}, said: "
                                                f"'{p['words']}')" for p in prefs) if prefs else "none"))
    return "\n".join(lines)
