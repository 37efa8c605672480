"""The docs: docs/grammar.md is generated from the rule table and every example in it means what it
says; every path the README and docs/*.md name exists."""

import re

import pytest
from conftest import ROOT

from planner_service.interpret.grammar import RULES, parse_mission
from planner_service.interpret.grammar.docs import render
from planner_service.interpret.grammar.table import CLASSES

EXAMPLES = [(rule.name, example) for rule in RULES for example in rule.examples]


def test_the_grammar_reference_is_generated_from_the_rule_table():
    assert (ROOT / "docs" / "grammar.md").read_text() == render(), \
        "run: .venv/bin/python -m planner_service.interpret.grammar.docs"


@pytest.mark.parametrize("rule,example", EXAMPLES, ids=[f"{r}: {e.mission}" for r, e in EXAMPLES])
def test_every_example_means_what_the_reference_says(rule, example):
    assert example.problems(parse_mission) == []


def test_every_rule_and_every_class_has_examples():
    assert all(rule.examples for rule in RULES)
    assert {rule.cls for rule in RULES} == set(CLASSES)
    assert len(EXAMPLES) > 80


def test_a_wrong_documented_meaning_is_caught():
    from planner_service.interpret.grammar.table import Example
    assert Example("Build an L", ("build the letter T",)).problems(parse_mission)
    assert Example("Build an L", asks="Which").problems(parse_mission)
    assert Example("Build an L", refuses="cake").problems(parse_mission)
    assert Example("Build an L, please", ("build the letter L",), ignored=()).problems(parse_mission)


# --- every repository path the README and docs/*.md name exists (issue 22: docs/architecture.md
# pointed at execution/monitor.py and interpret/grammar.py long after they were gone) ---------------

_EXTENSIONS = (".py", ".md", ".json", ".jsonl", ".json5", ".yaml", ".yml", ".xml", ".toml", ".fjs", ".png", ".js",
               ".css", ".html")
# Names of the user's own files and of what commands write, which the docs name as examples.
_NOT_IN_THE_REPOSITORY = {"PLAN.json", "problem.json", "plan.json", "l.json", "out/final.png", "out/trace.json", "arm.json",
                          "docker/secrets/", "docker/secrets/tessera-api-token", "docker/secrets/postgres-password",
                          "results.json", "my_lab.yaml", "acl.json", "slow-arm.json"}


def _named_paths(text: str) -> set[str]:
    """What a document names as a path: link targets, and the words of code spans that look like a
    path of this repository (a top-level folder of it, or a file name with a known extension)."""
    top = {p.name for p in ROOT.iterdir()} - {".git", ".venv"}
    found = set(re.findall(r"\]\(([^)#\s]+)", text))
    for span in re.findall(r"`([^`\n]+)`", text):
        found |= set(re.split(r"[\s,;()]+", span))
    out = set()
    for word in found:
        word = word.strip(".:")
        if not word or word.startswith(("http", "../", "/", "~", "$", "-")) or re.search(r"[*{}<>\[\]=:@|\"'?]", word):
            continue
        if ("/" in word and word.split("/")[0] in top) or word.endswith(_EXTENSIONS):
            out.add(word)
    return out


@pytest.mark.parametrize("doc", ["README.md", *sorted(f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md"))])
def test_every_path_the_docs_name_exists(doc):
    files = {p.name for p in ROOT.rglob("*") if ".git" not in p.parts and ".venv" not in p.parts}
    bases = (ROOT, ROOT / "planner_service", (ROOT / doc).parent)
    missing = []
    for path in sorted(_named_paths((ROOT / doc).read_text()) - _NOT_IN_THE_REPOSITORY):
        if "/" in path.rstrip("/"):
            exists = any((base / path).exists() for base in bases)
        else:  # a bare file name, in a list under its folder: it must be somewhere in the repository
            exists = path.rstrip("/") in files or any((base / path).exists() for base in bases)
        if not exists:
            missing.append(path)
    assert not missing, f"{doc} names paths that do not exist: {missing}"


def test_the_path_check_sees_a_stale_path():
    assert {"execution/monitor.py", "interpret/grammar.py"} <= _named_paths(
        "see `execution/monitor.py` and [the grammar](interpret/grammar.py)")
    assert not (ROOT / "planner_service" / "execution" / "monitor.py").exists()


def test_the_readme_make_demo_output_shows_what_the_mission_was_read_as():
    """`tessera demo` prints the "Understood" lines as `tessera plan` does (issue 22); the README's
    `make demo` excerpt shows them for the Makefile's mission, as the offline interpreter reads it."""
    mission = re.search(r"^MISSION \?= (.+)$", (ROOT / "Makefile").read_text(), re.M)[1]
    spec = parse_mission(mission)
    lines = [f"Understood: {'; '.join(spec.meaning())}", *(n[0].upper() + n[1:] for n in spec.reading_notes())]
    text = (ROOT / "README.md").read_text()
    excerpt = re.search(r"```\n\$ make demo\n(.*?)```", text, re.S)[1]
    assert f'`tessera demo "{mission}" --speed 2`' in text
    assert "\n".join(lines) in excerpt, lines


def test_the_readme_limits_name_the_commands_that_have_wall_limit_and_fast():
    """Issue 22: the Limits section said only `tessera solve` had them, when `plan` had both too."""
    from planner_service.cli import build_parser
    from planner_service.settings import Settings

    parser = build_parser(Settings())
    sub = next(a for a in parser._actions if a.choices and "plan" in a.choices)
    having = {name for name, command in sub.choices.items()
              if {"--wall-limit", "--fast"} <= {o for a in command._actions for o in a.option_strings}}
    limits = (ROOT / "README.md").read_text().split("## Limits, for now")[1]
    said = re.search(r"`--wall-limit` and `--fast` are there on (`tessera \w+`(?:, `\w+`)* and `\w+`)", " ".join(limits.split()))
    assert said, "the Limits section says which commands have --wall-limit and --fast"
    assert set(re.findall(r"`(?:tessera )?(\w+)`", said[1])) == having == {"plan", "solve", "demo", "eval"}
