"""`tessera router`: a Zenoh router in Python, with the world's credentials and access rules."""

from __future__ import annotations

import argparse
import sys

from rich.console import Console

from agents.access_control import PLANNER, access_control, router_zid, users_of
from agents.credentials import Credentials, load_users, new_users, write_users
from agents.errors import AgentsError
from agents.router import run_router
from planner_service.execution.world_layout import world_layout
from planner_service.service.exposure import ExposureError, open_router, write_api_token, write_postgres_password

from .options import world
from .output import EXIT_CANNOT, EXIT_OK, emit_json

__all__ = ["run"]


def run(args: argparse.Namespace, console: Console) -> int:
    layout = world_layout(world(args))
    try:
        if args.print_access_control:
            emit_json(access_control(layout))
            return EXIT_OK
        if args.new_users:
            routers = [u for u in (getattr(args, "mesh_users", None) or "").split(",") if u]
            for path in write_users(args.new_users, new_users([*users_of(layout), *routers]), own_dictionary=[PLANNER]):
                console.print(f"wrote {path}")
            console.print(f"wrote {write_api_token(args.new_users)} (the service's API token)")
            console.print(f"wrote {write_postgres_password(args.new_users)} (compose.yaml's PostgreSQL, profile replicated)")
            return EXIT_OK
        if exposed := open_router(args.listen, args.zenoh_users):
            if not args.insecure:
                print(f"router: cannot route: {exposed}. Give --zenoh-users FILE (`tessera router --new-users DIR` "
                      "writes one), or pass --insecure to route open anyway", file=sys.stderr)
                return EXIT_CANNOT
            console.print(f"[bold red]WARNING: {exposed}[/bold red] (--insecure)")
        mesh = getattr(args, "connect", None) or []
        mesh_users = [u for u in (getattr(args, "mesh_users", None) or "").split(",") if u]
        me = getattr(args, "zenoh_user", None)
        if args.zenoh_users and (mesh or mesh_users) and not (me and me in mesh_users):
            print("router: a mesh under --zenoh-users needs each router's name: give --mesh-users with the names of "
                  "all its routers (users of the users file) and --zenoh-user with this one's", file=sys.stderr)
            return EXIT_CANNOT
        if (mesh_users or me) and not args.zenoh_users:
            print("router: --mesh-users and --zenoh-user sign the mesh's links in: they need --zenoh-users",
                  file=sys.stderr)
            return EXIT_CANNOT
        access, credentials, zid = None, None, None
        if args.zenoh_users:
            users = load_users(args.zenoh_users)  # a bad file is a clear error, not zenoh's "invalid format"
            if missing := [u for u in mesh_users if u not in users]:
                print(f"router: no credentials for the mesh's {', '.join(missing)} in {args.zenoh_users}",
                      file=sys.stderr)
                return EXIT_CANNOT
            access = access_control(layout, {u: users[u] for u in mesh_users})
            if me:
                # Its own line of the users file: the other routers authenticate its links with it.
                credentials = Credentials(me, users[me])
                zid = router_zid(me, users[me])
            if missing := [u for u in users_of(layout) if u not in users]:
                console.print(f"note: no credentials for {', '.join(missing)} in {args.zenoh_users}: they cannot join")
            if unknown := sorted(set(users) - set(users_of(layout)) - set(mesh_users)):
                console.print(f"note: {', '.join(unknown)} may join but write nothing: not users of the world")
        who = "users of " + args.zenoh_users if args.zenoh_users else "anyone"
        linked = f", linked to {', '.join(mesh)}" if mesh else ""
        run_router(args.listen, users_file=args.zenoh_users, access=access, mesh=mesh, credentials=credentials, zid=zid,
                   on_ready=lambda: console.print(f"routing on {args.listen} for {who}{linked}; Ctrl-C stops"))
    except (AgentsError, ExposureError) as exc:
        print(f"router: {exc}", file=sys.stderr)
        return EXIT_CANNOT
    return EXIT_OK
