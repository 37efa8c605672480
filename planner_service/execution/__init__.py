"""Execution: a checked plan is carried out by the agents over the bus, and repaired while it runs.
The loop alone lives here; the demo application is the CLI's (cli/demo_run.py), the fault tooling
sits beside the simulated workers (agents/faults.py), the worker pool is the service's.

- `dispatcher`: the loop of one mission: what arrives, what is sent, the revisions published.
- `inbox`: what reaches the loop, stamped with when it arrived.
- `release`: a task goes to its agent when everything it waits for is done.
- `acknowledgements`: assignments sent again when unheard; a `done` confirmed by its block's pose.
- `resume`: picking a mission up after a restart, or after a router outage.
- `link_watch`: an agent gone, told apart from a router outage.
- `tasks`: a task's record and the state machine of its status.
- `plan_state`: the plan in force: what waits for what, the predicted (shifted) times, the objective.
- `clock`: the mission clock, and plan seconds.
- `adaptation`: what each deviation calls for (Lippi's shift-or-reallocate, retries, takeovers...).
- `repairs`: the remaining work solved off the loop, on a snapshot, applied only if it still fits.
- `revision_check`: every revision through the independent checker before anything is sent.
- `live_table`: the one live model of the table, from the block poses; the verification.
- `versions`: the protocol version spoken to each agent.
- `run_view`: a running mission as the fault injector reads it.
- `estimates`: asking the live agents about their options before allocating.
- `progress`: a mission's tasks and statuses as its log tells them (for the service).
- `stored_plan`: a plan read back from JSON (`tessera plan --json`, the store).
- `world_layout`: the World (and the live table) as the protocol's WorldLayout, served to the agents.
- `planner_bus`: the planner's Zenoh session.
"""
