"""`python -m bench.interpreter`: how fast and how right the offline interpreter is.

Writes interpreter.json and interpreter.md (to bench/results/ with --save, else to eval-results/bench/):
- latency of `parse_mission` (what the interpreter and the chat call) and of the parser's core
  `read` (which reads the whole text, even past the 2000 characters a mission may have) on 20 kB
  texts of several kinds, on 2 kB missions, on `"me  " * 14 + "x"`, and on thousands of random texts;
- accuracy of `tessera eval --adapter offline` on the corpora in bench/corpus/ and the public one,
  overall and per class (solver: explicit time limit, workers and seed), and per family how each case was
  answered: planned as meant, asked back, refused, planned otherwise, or planned past a meaning-bearing span.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import platform
import random
import statistics
import string
import time
from pathlib import Path

import cp_models as cp
from bench.results_dir import add_save_flag, results_dir
from planner_service.cli.options import world_from_args
from planner_service.errors import MissionError
from planner_service.evaluation.harness import DEFAULT_CORPUS, evaluate, load_corpus
from planner_service.interpret.grammar import parse_mission, read
from planner_service.interpret.grammar.lexicon import PHRASES
from planner_service.interpret.grammar.meaning import meaningful
from planner_service.interpret.llm import OfflineModel

ROOT = Path(__file__).resolve().parent.parent
CORPUS_DIR = ROOT / "bench" / "corpus"


def _held_out_number(path: Path) -> int:
    return int(path.stem.removeprefix("heldout") or 1)


# Every held-out file in the order it was written (heldout.jsonl first, then heldout2 ... heldoutN).
CORPORA = {
    "dev (bench/corpus/phrasings.jsonl)": CORPUS_DIR / "phrasings.jsonl",
    **{f"held-out {_held_out_number(p)} (bench/corpus/{p.name})": p
       for p in sorted(CORPUS_DIR.glob("heldout*.jsonl"), key=_held_out_number)},
    # the blind development corpora (dev22.jsonl ...), written blind and tuned on in their own round
    **{f"blind dev {p.stem.removeprefix('dev')} (bench/corpus/{p.name})": p for p in sorted(CORPUS_DIR.glob("dev*.jsonl"))},
    "public (missions/public.jsonl)": DEFAULT_CORPUS,
}
MISSION = "Build the letter L; the human places the corners, then the stem before the foot, within 60 seconds. "


def _machine() -> dict:
    return {"python": platform.python_version(), "cpus": os.cpu_count(), "platform": platform.platform(),
            "load_average_1m": round(os.getloadavg()[0], 2)}  # other work on the machine slows every figure


def _texts(size: int, rng: random.Random) -> dict[str, str]:
    words = sorted({w for phrase in PHRASES for w in phrase} | {"robot", "human", "build", "letter", "L", "T"})
    junk = " ".join("".join(rng.choice(string.ascii_lowercase) for _ in range(rng.randint(4, 9))) for _ in range(size))
    return {k: v[:size] for k, v in {
        "random printable": "".join(rng.choice(string.printable) for _ in range(size)),
        "lexicon words": " ".join(rng.choice(words) for _ in range(size)),
        "a mission, repeated": MISSION * (size // len(MISSION) + 1),
        "unknown words (typo look-ups)": junk,
        "numbers": " ".join(str(rng.randint(-10**6, 10**25)) for _ in range(size)),
        "brackets": "[(" * size,
        "quotes": "'a \"b " * size,
        "'me  ' repeated": "me  " * size,
        "one long word": "x" * size,
        "unicode": "".join(chr(rng.randint(0x80, 0x2FFF)) for _ in range(size)),
    }.items()}


def _time(fn, text: str, runs: int) -> list[float]:
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        try:
            fn(text)
        except MissionError:
            pass
        out.append(time.perf_counter() - t0)
    return out


def _ms(values: list[float]) -> dict:
    ordered = sorted(values)
    return {"median_ms": round(statistics.median(ordered) * 1000, 3), "max_ms": round(ordered[-1] * 1000, 3),
            "p99_ms": round(ordered[min(len(ordered) - 1, int(len(ordered) * 0.99))] * 1000, 3)}


def _fuzz(rng: random.Random, n: int) -> list[str]:
    alphabet = string.printable + "éßΩ建🚀"
    words = [w for phrase in PHRASES for w in phrase] + list("LTHEIUXO0123456789")
    out = []
    for i in range(n):
        size = rng.randint(0, 2000)
        if i % 3 == 0:
            out.append("".join(rng.choice(alphabet) for _ in range(size)))
        elif i % 3 == 1:
            out.append(" ".join(rng.choice(words) for _ in range(size // 5))[:2000])
        else:
            pieces = [MISSION, "me  ", "then ", "before ", "and ", ", ", "the robot ", "at most 3 ", "[1, 2] "]
            out.append("".join(rng.choice(pieces) for _ in range(size // 8))[:2000])
    return out


def bench_latency(runs: int = 10, fuzz: int = 3000, seed: int = 0) -> dict:
    rng = random.Random(seed)
    parse_mission("Build an L")  # warm the lexicon and caches once
    big, mission_size = _texts(20_000, rng), _texts(2_000, rng)
    rows = []
    for kind in big:
        rows.append({"kind": kind, "chars": len(big[kind]),
                     "parse_mission_20k": _ms(_time(parse_mission, big[kind], runs)),
                     "read_20k": _ms(_time(read, big[kind], runs)),
                     "parse_mission_2k": _ms(_time(parse_mission, mission_size[kind], runs))})
    texts = _fuzz(rng, fuzz)
    fuzz_times = [t for text in texts for t in _time(parse_mission, text, 1)]
    worst = max(range(len(texts)), key=lambda i: fuzz_times[i])
    return {
        "runs": runs,
        "texts": rows,
        "me14x": _ms(_time(parse_mission, "me  " * 14 + "x", 50)),
        "fuzz": {"texts": fuzz, "max_chars": 2000, **_ms(fuzz_times), "worst_chars": len(texts[worst])},
    }


OUTCOMES = ("meant", "asked", "refused", "planned_otherwise", "planned_past")


def outcome(case, result) -> str:
    """How a case was answered (issue 20): planned as meant; asked back; refused; planned otherwise (a plan, not as
    meant); or planned past a meaning-bearing span: a plan where a question or a refusal was expected, or a plan
    that lists as ignored a span speaking of the mission (the offline grammar's own test of meaning, meaning.py)."""
    if result.exit_code != 0:
        return "asked" if result.error_kind == "clarification" else "refused"
    if case.expect.get("clarify") or case.expect.get("feasible") is False or _ignores_meaning(case.mission):
        return "planned_past"
    return "meant" if result.passed else "planned_otherwise"


def _ignores_meaning(mission: str) -> bool:
    try:
        return bool(meaningful(read(mission.strip())))
    except Exception:  # a text the grammar cannot read at all planned nothing past it
        return False


def bench_accuracy(time_limit_s: float, workers: int, seed: int) -> dict:
    params = cp.SolveParameters(time_limit_s=time_limit_s, workers=workers, seed=seed)
    out = {"parameters": params.model_dump(), "corpora": {}}
    for name, path in CORPORA.items():
        cases = load_corpus(path)
        report = asyncio.run(evaluate(cases, OfflineModel(), world_for=world_from_args, parameters=params,
                                      corpus=str(path)))
        s = report.summary
        families: dict[str, dict[str, int]] = {}
        for case, result in zip(cases, report.cases):
            counts = families.setdefault(result.cls, dict.fromkeys(OUTCOMES, 0))
            counts[outcome(case, result)] += 1
        out["corpora"][name] = {
            "cases": s.cases, "passed": s.passed, "accuracy": s.accuracy,
            "classes": {c: {"cases": v.cases, "passed": v.passed, "accuracy": v.accuracy} for c, v in s.classes.items()},
            "families": dict(sorted(families.items())),
            "planned_past": sum(f["planned_past"] for f in families.values()),
            "failed": [{"id": c.id, "mission": c.mission, "problems": c.problems} for c in report.cases if not c.passed],
        }
    return out


def markdown(results: dict) -> str:
    lat, acc = results["latency"], results["accuracy"]
    lines = ["# Interpreter benchmark (`python -m bench.interpreter`)", "", f"Machine: {results['machine']}", "",
             "## Latency", "",
             f"Each text {lat['runs']} times. `parse_mission` is what the interpreter and the chat call: it refuses a "
             "text over 2000 characters before reading it. `read` is the parser's core, made to read all 20 kB "
             "(every stage one pass with bounded look-ahead).", "",
             "| text | parse_mission 20 kB median / max | read 20 kB median / max | parse_mission 2 kB median / max |",
             "|---|---|---|---|"]
    for row in lat["texts"]:
        a, b, c = row["parse_mission_20k"], row["read_20k"], row["parse_mission_2k"]
        lines.append(f"| {row['kind']} | {a['median_ms']} / {a['max_ms']} ms | {b['median_ms']} / {b['max_ms']} ms | "
                     f"{c['median_ms']} / {c['max_ms']} ms |")
    f, m = lat["fuzz"], lat["me14x"]
    lines += ["", f"`\"me  \" * 14 + \"x\"`: median {m['median_ms']} ms, max {m['max_ms']} ms.", "",
              f"{f['texts']} random texts of up to {f['max_chars']} characters (printable and unicode characters, "
              f"lexicon words, mission pieces): median {f['median_ms']} ms, p99 {f['p99_ms']} ms, max {f['max_ms']} ms "
              f"(on a text of {f['worst_chars']} characters).", "",
              "## Accuracy (`tessera eval --adapter offline`)", "",
              f"Solver: {acc['parameters']}.", "",
              "| corpus | cases | accuracy | per class |", "|---|---|---|---|"]
    for name, c in acc["corpora"].items():
        per = ", ".join(f"{k} {v['passed']}/{v['cases']}" for k, v in c["classes"].items())
        lines.append(f"| {name} | {c['cases']} | {c['accuracy']:.1%} | {per} |")
    lines += ["", "### How each family was answered", "",
              "Planned as meant, asked back, refused, planned otherwise (a plan, not as meant), and planned past a "
              "meaning-bearing span (a plan where a question or a refusal was expected, or a plan that lists as "
              "ignored a span that speaks of the mission): the last is 0 when the interpreter never plans past a "
              "word that means something (issue 20).", "",
              "| corpus | planned past | per family: meant / asked / refused / otherwise / past |", "|---|---|---|"]
    for name, c in acc["corpora"].items():
        per = ", ".join(f"{k} {'/'.join(str(v[o]) for o in OUTCOMES)}" for k, v in c.get("families", {}).items())
        lines.append(f"| {name} | {c.get('planned_past', '')} | {per} |")
    for name, c in acc["corpora"].items():
        for fail in c["failed"]:
            lines.append(f"- failed in {name}: `{fail['mission']}`: {'; '.join(fail['problems'])[:200]}")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.interpreter", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--time-limit", type=float, default=2.0, help="seconds per solve in the accuracy runs (default 2)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--fuzz", type=int, default=3000, help="random texts for the worst-case latency (default 3000)")
    add_save_flag(parser)
    args = parser.parse_args()
    results = {"machine": _machine(), "latency": bench_latency(fuzz=args.fuzz, seed=args.seed),
               "accuracy": bench_accuracy(args.time_limit, args.workers, args.seed)}
    folder = results_dir(args.save)
    (folder / "interpreter.json").write_text(json.dumps(results, indent=2) + "\n")
    (folder / "interpreter.md").write_text(markdown(results))
    print(markdown(results))
    print(f"figures written to {folder}/" + ("" if args.save else " (--save writes them to bench/results/)"))


if __name__ == "__main__":
    main()
