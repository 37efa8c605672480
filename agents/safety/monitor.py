"""`tessera safety`: the speed and separation monitor, a process of its own (docs/safety.md).

It joins the bus as the Zenoh user `safety`, hears every agent's `safety_pose` on
`tessera/agents/*/pose`, and for every arm and every person computes the separation between the
person's hands and the arm's capsules and the arm's protective separation distance (ssm.py). It
commands each arm on `tessera/safety/{arm}/command`: on every evaluation, which is every pose that
arrives and at least every HEARTBEAT_S, so the commands are also its heartbeat (an arm that hears
none for 200 ms stops by itself: governor.py). It lifts a stop when the person has left.

What it does not know, it does not guess: an arm or a person whose last pose is older than the
pose timeout, while its agent is alive, stops the arms it could be near; an agent whose liveliness
token is gone is forgotten once its poses stop. A simulation flat out (time factor 0) has no bound
on its reaction in its own time: its arms are stopped.

It measures as it goes (the judge, ssm.required_now): the least separation with the protective
distance at that moment, the time an arm moved while the separation was below what its speed
needed (a violation), the stops, the time at reduced speed and stopped, and its own loop latency (a
pose in to the commands out). `tessera/safety/summary` answers that at any time (`safety_summary`).
"""

from __future__ import annotations

import argparse
import json
import logging
import random
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..bus import Bus, ZenohBus
from ..credentials import Credentials, read_password
from ..errors import AgentsError, CredentialsError
from ..inbound import DropLog, receive
from ..protocol import Keys, SafetyCommand, SafetyPose, SafetySummary, SafetyTransition, encode
from ..stopping import stop_on_signals, watch_planner
from .ssm import ArmState, SsmParameters, decide, judge_reaction_s, reaction_time_s, required_now, separation

__all__ = ["DEFAULT_ENDPOINT", "HEARTBEAT_S", "SafetyMonitor", "arguments", "load_parameters", "main", "run_main"]

log = logging.getLogger("tessera.safety")

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
HEARTBEAT_S = 0.05  # wall s: commands go out at least this often (20 Hz), poses or not
FORGET_AFTER_S = 1.0  # wall s: a body whose agent's token is gone, silent this long, is forgotten
MAX_STEP_S = 0.1  # wall s: the longest interval one evaluation accounts for (a stall is not time at a mode)
MAX_TRANSITIONS = 500  # kept in the summary
MAX_SAMPLES = 200_000  # latencies kept for the percentiles: all of them up to this, then a uniform sample


@dataclass
class _Body:
    pose: SafetyPose
    heard_at: float  # monotonic


@dataclass
class _Arm:
    mode: str = "stop"  # until its first evaluation says otherwise
    mode_since: float = 0.0
    clear_since: float | None = None
    stop_sent_at: float | None = None
    judged_seq: int = -1
    judged_wall_s: float | None = None
    last: SafetyCommand | None = None


@dataclass
class _Measures:
    since_wall_s: float = field(default_factory=time.time)
    evaluations: int = 0
    min_separation_m: float | None = None
    protective_distance_m: float | None = None
    min_arm: str | None = None
    min_person: str | None = None
    min_arm_speed_m_s: float | None = None
    violations_s: float = 0.0
    stops: int = 0
    reduced_s: float = 0.0
    stopped_s: float = 0.0
    latencies_ms: list[float] = field(default_factory=list)
    ages_ms: list[float] = field(default_factory=list)
    seen: int = 0  # latencies measured (kept or not)
    over_budget: int = 0  # of them, longer than the monitor's budget
    transitions: list[SafetyTransition] = field(default_factory=list)


def _percentile(values: list[float], q: float) -> float | None:
    if not values:
        return None
    ordered = sorted(values)
    return round(ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))], 3)


class SafetyMonitor:
    """The monitor on a bus: `start` listens and serves, `run` evaluates until stopped."""

    def __init__(self, bus: Bus, parameters: SsmParameters | None = None, *, heartbeat_s: float = HEARTBEAT_S):
        self.bus = bus
        self.p = parameters or SsmParameters()
        self.heartbeat_s = heartbeat_s
        self.drops = DropLog(log)
        self.bodies: dict[str, _Body] = {}
        self.alive: set[str] = set()
        self.arms: dict[str, _Arm] = {}
        self.measures = _Measures()
        self._seq = 0
        self._arrivals: list[float] = []  # perf_counter of each pose not yet evaluated
        self._ages: list[float] = []  # how old each of them was on arrival, wall ms
        self._sampler = random.Random(0)
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._last_eval: float | None = None
        self._handles: list = []

    # --- the bus's side (zenoh's threads) -----------------------------------------------------

    def start(self) -> None:
        self._handles += [
            self.bus.watch_liveliness(Keys.ALIVE_ALL, self._on_alive),
            self.bus.subscribe(Keys.POSES_ALL, self._on_pose),
            self.bus.serve(Keys.SAFETY_SUMMARY, lambda _: encode(self.summary())),
            self.bus.declare_token(Keys.SAFETY_ALIVE),
        ]

    def close(self) -> None:
        for handle in reversed(self._handles):
            handle.close()
        self._handles.clear()

    def _on_alive(self, key: str, up: bool) -> None:
        agent = Keys.agent_of(key)
        with self._lock:
            (self.alive.add if up else self.alive.discard)(agent)

    def _on_pose(self, key: str, payload: bytes) -> None:
        arrived, wall = time.perf_counter(), time.time()
        pose = receive(key, payload, SafetyPose, self.drops)
        if pose is None:
            return
        if pose.agent_id != Keys.agent_of(key):  # the key's agent is the one the access rules vouch for
            self.drops.drop(key, "a safety pose of another agent than the key's")
            return
        with self._lock:
            self.bodies[pose.agent_id] = _Body(pose, time.monotonic())
            self._arrivals.append(arrived)
            self._ages.append((wall - pose.wall_time_s) * 1000.0)
        self._wake.set()

    # --- the loop -----------------------------------------------------------------------------

    def run(self, stop: threading.Event) -> None:
        """Evaluate on every pose, and every heartbeat without one, until `stop` is set."""
        while not stop.is_set():
            self._wake.wait(self.heartbeat_s)
            self._wake.clear()
            self.evaluate()

    def evaluate(self) -> list[SafetyCommand]:
        """Decide and publish every arm's command now; the judge and the measures follow."""
        with self._lock:  # the state is this loop's; the lock keeps the summary's reading of it whole
            now, wall = time.monotonic(), time.time()
            bodies = dict(self.bodies)
            alive = set(self.alive)
            arrivals, self._arrivals = self._arrivals, []
            ages, self._ages = self._ages, []
            self._forget(bodies, now)
            step_s = 0.0 if self._last_eval is None else min(MAX_STEP_S, now - self._last_eval)
            self._last_eval = now
            arms = {a: b for a, b in bodies.items() if b.pose.kind == "manipulator"}
            people = {a: b for a, b in bodies.items() if b.pose.kind == "human"}
            commands = [self._decide(arm_id, body, people, alive, now, wall, step_s) for arm_id, body in sorted(arms.items())]
        for command in commands:
            self.bus.publish(Keys.safety_command(command.arm_id), encode(command))
        done = time.perf_counter()
        with self._lock:
            m = self.measures
            m.evaluations += 1
            budget_ms = self.p.monitor_budget_s * 1000.0
            for latency, age in zip(((done - t) * 1000.0 for t in arrivals), ages):
                m.over_budget += latency > budget_ms
                self._keep(m.latencies_ms, latency, m.seen)
                self._keep(m.ages_ms, age, m.seen)
                m.seen += 1
        return commands

    def _keep(self, samples: list[float], value: float, seen: int) -> None:
        """Reservoir sampling: every value while there is room, then each with an equal chance."""
        if len(samples) < MAX_SAMPLES:
            samples.append(value)
        elif (slot := self._sampler.randrange(seen + 1)) < MAX_SAMPLES:
            samples[slot] = value

    def _forget(self, bodies: dict[str, _Body], now: float) -> None:
        for agent, body in list(bodies.items()):
            if agent not in self.alive and now - body.heard_at > FORGET_AFTER_S:
                log.info("forgot %s: its agent is gone and its poses stopped", agent)
                del bodies[agent], self.bodies[agent]
                self.arms.pop(agent, None)

    def _decide(self, arm_id: str, body: _Body, people: dict[str, _Body], alive: set[str], now: float, wall: float, step_s: float) -> SafetyCommand:
        p, pose = self.p, body.pose
        arm = self.arms.setdefault(arm_id, _Arm(mode_since=now))
        factor = max([pose.time_factor, *(b.pose.time_factor for b in people.values())])
        stale = [a for a, b in ((arm_id, body), *people.items()) if now - b.heard_at > p.pose_timeout_s and a in alive]
        state = ArmState(
            speed_m_s=pose.speed_m_s,
            speed_scale=pose.speed_scale,
            max_speed_m_s=pose.max_speed_m_s or 0.0,
            stop_time_s=pose.stop_time_s or 0.0,
            stopping=pose.obeying in ("stop", "silent"),
        )
        fresh = {a: b for a, b in people.items() if a not in stale}
        nearest = None
        for person, b in sorted(fresh.items()):
            sep = separation(((h.name, h.center_m, h.radius_m) for h in b.pose.hands), ((c.name, c.a_m, c.b_m, c.radius_m) for c in pose.capsules))
            if sep is not None and (nearest is None or sep.distance_m < nearest[1].distance_m):
                nearest = (person, sep)
        reaction_s = reaction_time_s(p, factor)
        person = nearest[0] if nearest else None
        distance = nearest[1].distance_m if nearest else None
        protective, scale = None, 0.0
        if stale:
            mode, reason = "stop", f"no fresh pose of {', '.join(sorted(stale))} (older than {p.pose_timeout_s * 1000:.0f} ms)"
        elif factor <= 0:
            mode, reason = "stop", "a simulation flat out (time factor 0): no reaction time bounds it"
        elif pose.max_speed_m_s is None or pose.stop_time_s is None:
            mode, reason = "stop", f"{arm_id}'s pose says neither its full speed nor its stopping time"
        else:
            clear_for = 0.0 if arm.clear_since is None else now - arm.clear_since
            decision = decide(p, state, distance, reaction_s, arm.mode, clear_for)
            arm.clear_since = (arm.clear_since if arm.clear_since is not None else now) if decision.may_rise else None
            mode, scale, protective = decision.mode, decision.speed_scale, decision.stop_m
            reason = (
                "no person near"
                if distance is None
                else f"{person}'s {nearest[1].hand} {distance:.3f} m from {arm_id}'s {nearest[1].capsule}; "
                f"stop within {decision.stop_m:.3f} m, full speed beyond {decision.full_m:.3f} m"
            )
        self._account(arm_id, arm, mode, now, wall, step_s * max(factor, 0.0), distance, protective, person, reason)
        if distance is not None and factor > 0 and pose.max_speed_m_s:
            self._judge(arm_id, arm, pose, state, distance, person, factor, now)
        self._seq += 1
        arm.last = SafetyCommand(
            arm_id=arm_id,
            mode=mode,
            speed_scale=scale,
            seq=self._seq,
            monitor=self.bus.session_id,
            wall_time_s=wall,
            separation_m=None if distance is None else round(distance, 4),
            protective_distance_m=None if protective is None else round(protective, 4),
            person=person,
            reason=reason,
        )
        return arm.last

    def _account(
        self,
        arm_id: str,
        arm: _Arm,
        mode: str,
        now: float,
        wall: float,
        own_s: float,
        distance: float | None,
        protective: float | None,
        person: str | None,
        reason: str,
    ) -> None:
        m = self.measures
        if arm.mode == "reduced":
            m.reduced_s += own_s
        elif arm.mode == "stop":
            m.stopped_s += own_s
        if mode == arm.mode and arm.last is not None:
            return
        if mode == "stop" and (arm.mode != "stop" or arm.last is None):
            arm.stop_sent_at = now
            if arm.last is not None:  # the first command of an arm is a stop until it is seen: no protective stop
                m.stops += 1
        elif mode != "stop":
            arm.stop_sent_at = None
        if arm.last is not None or mode != "stop":
            log.info("%s: %s -> %s (%s)", arm_id, arm.mode, mode, reason)
            if len(m.transitions) < MAX_TRANSITIONS:
                m.transitions.append(
                    SafetyTransition(
                        arm_id=arm_id,
                        mode=mode,
                        wall_time_s=round(wall, 4),
                        person=person,
                        reason=reason,
                        separation_m=None if distance is None else round(distance, 4),
                        protective_distance_m=None if protective is None else round(protective, 4),
                    )
                )
        arm.mode, arm.mode_since, arm.clear_since = mode, now, None  # the next step up waits its own dwell

    def _judge(
        self, arm_id: str, arm: _Arm, pose: SafetyPose, state: ArmState, distance: float, person: str | None, factor: float, now: float
    ) -> None:
        """Once per pose of the arm: did it move faster than the separation allowed?"""
        if pose.seq == arm.judged_seq:
            return
        interval_s = 0.0 if arm.judged_wall_s is None else min(MAX_STEP_S, max(0.0, pose.wall_time_s - arm.judged_wall_s))
        arm.judged_seq, arm.judged_wall_s = pose.seq, pose.wall_time_s
        if state.stopping:
            left = 0.0
        elif arm.stop_sent_at is not None:
            left = max(0.0, judge_reaction_s(self.p, factor) - (now - arm.stop_sent_at) * factor)
        else:
            left = judge_reaction_s(self.p, factor)
        needed = required_now(self.p, state, left).total_m
        m = self.measures
        if state.speed_m_s > self.p.moving_tolerance_m_s and distance < needed:
            m.violations_s += interval_s * factor
            log.warning(
                "VIOLATION: %s moving at %.3f m/s with %s %.3f m away, below the %.3f m its speed needs",
                arm_id,
                state.speed_m_s,
                person,
                distance,
                needed,
            )
        if m.min_separation_m is None or distance < m.min_separation_m:
            m.min_separation_m, m.protective_distance_m = distance, needed
            m.min_arm, m.min_person, m.min_arm_speed_m_s = arm_id, person, state.speed_m_s

    # --- what it measured -----------------------------------------------------------------------

    def summary(self) -> SafetySummary:
        with self._lock:
            m = self.measures
            latencies, ages = list(m.latencies_ms), list(m.ages_ms)
            people = sorted(a for a, b in self.bodies.items() if b.pose.kind == "human")
            arms = sorted(self.arms)
            transitions = list(m.transitions)
        return SafetySummary(
            monitor=self.bus.session_id,
            since_wall_s=round(m.since_wall_s, 3),
            arms=arms,
            people=people,
            evaluations=m.evaluations,
            min_separation_m=None if m.min_separation_m is None else round(m.min_separation_m, 4),
            protective_distance_m=None if m.protective_distance_m is None else round(m.protective_distance_m, 4),
            min_separation_arm=m.min_arm,
            min_separation_person=m.min_person,
            min_separation_arm_speed_m_s=None if m.min_arm_speed_m_s is None else round(m.min_arm_speed_m_s, 4),
            violations_s=round(m.violations_s, 4),
            stops=m.stops,
            reduced_speed_s=round(m.reduced_s, 3),
            stopped_s=round(m.stopped_s, 3),
            monitor_p50_ms=_percentile(latencies, 0.5),
            monitor_p99_ms=_percentile(latencies, 0.99),
            monitor_over_budget=m.over_budget,
            monitor_budget_ms=self.p.monitor_budget_s * 1000.0,
            pose_age_p99_ms=_percentile(ages, 0.99),
            transitions=transitions,
        )


def load_parameters(path: str | Path | None) -> SsmParameters:
    """The defaults, or a JSON file of some of SsmParameters' fields over them (refused if it names others)."""
    if path is None:
        return SsmParameters()
    try:
        return SsmParameters.model_validate(json.loads(Path(path).read_text()))
    except OSError as exc:
        raise AgentsError(f"cannot read the safety parameters {path}: {exc.strerror or exc}") from None
    except ValueError as exc:  # JSON, or pydantic's ValidationError
        raise AgentsError(f"{path} holds no safety parameters: {str(exc).splitlines()[0]}") from None


def main(
    *,
    connect: str = DEFAULT_ENDPOINT,
    parameters: str | None = None,
    zenoh_user: str | None = None,
    password_file: str | None = None,
    stop: threading.Event | None = None,
) -> int:
    """Run the monitor until stopped. With `zenoh_user` (normally `safety`), the session presents it
    with the password from `password_file` or $TESSERA_ZENOH_PASSWORD."""
    stop = stop_on_signals(stop)
    try:
        settings = load_parameters(parameters)
        if password_file and not zenoh_user:
            raise CredentialsError("--zenoh-password-file needs --zenoh-user (whose password it is)")
        credentials = Credentials(zenoh_user, read_password(password_file)) if zenoh_user else None
        with ZenohBus(connect=connect, stop=stop, credentials=credentials) as bus:
            monitor = SafetyMonitor(bus, settings)
            monitor.start()
            watch_planner(bus, stop)  # gone with the planner, as its workers are
            log.info("safety monitor: poses on %s, commands on %s every %g ms at least", Keys.POSES_ALL, Keys.SAFETY_COMMANDS_ALL, HEARTBEAT_S * 1000)
            try:
                monitor.run(stop)
            finally:
                summary = monitor.summary()
                monitor.close()
                log.info("safety summary: %s", summary.model_dump_json(exclude={"transitions"}))
    except (AgentsError, ValueError) as exc:
        print(f"safety: {exc}", file=sys.stderr)
        return 2
    return 0


def arguments(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m agents.safety")
    parser.add_argument("--zenoh-connect", default=DEFAULT_ENDPOINT)
    parser.add_argument("--parameters", metavar="FILE", help="JSON: safety parameters over the defaults")
    parser.add_argument("--zenoh-user")
    parser.add_argument("--zenoh-password-file")
    return parser.parse_args(argv)


def run_main(argv: list[str] | None = None) -> int:
    """`python -m agents.safety ARGS` (what demo and serve spawn)."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    a = arguments(argv)
    return main(connect=a.zenoh_connect, parameters=a.parameters, zenoh_user=a.zenoh_user, password_file=a.zenoh_password_file)
