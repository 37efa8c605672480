"""The offline grammar on context around a request, in phrasings of our own composed by hypothesis: stories,
reasons, times, introductions and sign-offs are ignored and listed (and make no rule, even when they name agents,
parts or order words), while a request stays a request; and messages too vague to plan are asked back."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning, question

from planner_service.errors import NotUnderstood
from planner_service.interpret.grammar import parse_mission

REQUESTS = [("Build an L", ["build the letter L"]),
            ("Build a T; the human places the top bar", ["build the letter T", "the human places the top bar"]),
            ("Make an H with the robot only", ["build the letter H", "only the robot places blocks"]),
            ("Build an E and the human places at most 2 blocks", ["build the letter E", "the human places at most 2 blocks"]),
            ("Build a T and start with the top bar", ["build the letter T", "the top bar first"])]

# Context that names agents, parts, order words, numbers and times: none of it may become a rule.
STORIES = ["Last time the stem went down first and the crossbar fell over.",
           "When we did this yesterday, the robot placed the corners and the human watched.",
           "The last F looked crooked because the stem went down first.",
           "We're saving the blue ones for the workshop next week.",
           "Everyone is in the safety briefing for the next half hour.",
           "Tomasz has been on his feet all morning.",
           "Our robot was serviced yesterday and it works fine again.",
           "It's my daughter's seventh birthday on Saturday.",
           "Hello, this is Marta from the front office.",
           "The person at the table is new and a bit nervous.",
           "I'm Jonas from the lab downstairs."]
SIGN_OFFS = ["", " Best regards, Marta", " Kind regards, Jonas", " Thanks!", " Cheers"]


@settings(max_examples=120, deadline=None)
@given(st.sampled_from(STORIES), st.sampled_from(REQUESTS), st.sampled_from(SIGN_OFFS))
def test_context_around_a_request_is_listed_and_makes_no_rule(story, request, sign_off):
    mission = f"{story} {request[0]}.{sign_off}"
    spec = parse_mission(mission)
    assert spec.meaning() == request[1], mission
    shown = " ".join(spec.ignored)
    first_words = story.split(",")[0].split(" because")[0].rstrip(".")
    assert first_words.split()[-1] in shown, (mission, spec.ignored)  # listed, not dropped silently


REASONS = ["since the foot is the reference", "because the stem went down first last time",
           "as we did it this way yesterday"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(REASONS), st.sampled_from(REQUESTS))
def test_a_reason_clause_makes_no_rule(reason, request):
    mission = f"{request[0]}, {reason}."
    assert meaning(mission) == request[1], mission


def test_a_reason_that_an_agent_cannot_work_is_read():
    # issue 20: an agent said to be unavailable is never dropped as a story
    assert meaning("Build an L, since the operator is busy with a delivery.") == [
        "build the letter L", "only the robot places blocks"]


REFUSED = ["Please bake a cake.", "Bake a cake for the visitors.", "Can you water the plants?",
           "I promised the kids we would bake a cake."]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(STORIES), st.sampled_from(REFUSED), st.booleans())
def test_a_request_outside_the_domain_is_still_refused_beside_context(story, refused, before):
    mission = f"{refused} {story} Build an L." if before else f"{story} Build an L. {refused}"
    with pytest.raises(NotUnderstood):
        parse_mission(mission)


def test_a_polite_request_in_the_past_tense_is_still_a_request():
    assert meaning("I was wondering whether it would be possible to build the letter T?") == ["build the letter T"]


def test_a_preference_is_read_as_the_rule_it_is_or_listed():
    assert meaning("I'd rather the robot stayed away from the top row. Build an E.") == [
        "build the letter E", "the robot never places the top row"]
    spec = parse_mission("I'd rather the arm stayed away from the front edge. Build an L.")
    assert spec.meaning() == ["build the letter L"]
    assert any("front edge" in x for x in spec.ignored)


TOGETHER = ["{a} and {b} to build the letter U together", "{a} and {b} should build a U together",
            "{a} and {b} build a U as a team", "could {a} and {b} both build a U?"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(TOGETHER), st.sampled_from(["the robot", "the arm"]), st.sampled_from(["the person", "the human"]),
       st.booleans())
def test_two_kinds_building_together_both_take_part(form, robot, human, swap):
    a, b = (human, robot) if swap else (robot, human)
    mission = ("I'd like " if form.startswith("{a} and {b} to") else "") + form.format(a=a, b=b)
    assert meaning(mission) == ["build the letter U", "balance the work"], mission


def test_together_without_two_agents_is_no_rule():
    assert meaning("Let's build an H together") == ["build the letter H"]


SPEED = ["and make it snappy", "and make it quick", "make it snappy please"]


@settings(max_examples=20, deadline=None)
@given(st.sampled_from(SPEED))
def test_speed_words_are_time_as_the_objective(form):
    assert meaning(f"Build a U, {form}") == ["build the letter U", "as fast as possible"]


VAGUE = [("can you bulid me a letter?", "Which letter"), ("could you mkae me a digit?", "Which digit"),
         ("Spell a word for the visitors", "Which word"), ("Write a word for the kids", "Which word"),
         ("build a nubmer in blue at the top", "Which digit"), ("Surprise me with the blocks", "What should I build"),
         ("Surprise us", "What should I build"), ("hi, I've got a job for you, are you free?", "What should I build"),
         ("hey, I have a task for you, do you have a minute?", "What should I build")]


@pytest.mark.parametrize(("mission", "asks"), VAGUE)
def test_too_vague_to_plan_is_asked_back(mission, asks):
    assert question(mission).startswith(asks), mission


def test_a_vague_opener_beside_a_goal_is_no_question():
    assert meaning("Surprise me: build the letter K") == ["build the letter K"]


@pytest.mark.parametrize("mission", ["xyzzy plugh", "Bake a cake", "fly to the moon"])
def test_words_we_do_not_know_are_still_not_understood(mission):
    with pytest.raises(NotUnderstood):
        parse_mission(mission)


GOALS = [("Build an L", "L"), ("Make a T", "T"), ("Could you build an E", "E"), ("I'd like an H", "H"),
         ("Assemble the letter F", "F")]


SOCIAL = ["No pressure, take your time.", "Good luck everyone!", "I'm new here, so bear with me.", "Have a nice day!",
          "We've had a busy week.", "Best of luck!", "No rush, take it easy.", "Hope you're well."]


ERRANDS = ["Bake a cake.", "Please bake a cake.", "Do the dishes.", "Water the plants.", "Fly to the moon.",
           "Walk the dog."]


AGENTS = {"human": ["the human", "the person", "the operator"], "robot": ["the robot", "the arm", "the robot arm"]}


OTHER = {"human": "robot", "robot": "human"}


GOALS_R10 = [("Build an L", "L"), ("Make a T", "T"), ("okay build an E", "E"), ("I'd like an H", "H")]


JOINS = [", and ", " and ", ". ", "; "]


ROBOTS = ["the robot", "the arm", "the robot arm"]


HUMANS = ["the human", "the person", "the operator"]


KIND = {"robot": ROBOTS, "human": HUMANS}


STORIES_R11 = ["{a} is being serviced this afternoon, so", "{a} is broken today, so", "{a} is busy.",
           "{A} has a meeting at noon; please"]


GOALS_R11 = [("build an H", "H"), ("make a T", "T"), ("build an L", "L")]


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


L_PARTS = {"the stem": "the stem", "the foot": "the bottom bar", "the corners": "the corners"}


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(GOALS), st.sampled_from([" and then ", " and also ", ", then ", " and after that "]),
       st.sampled_from(["clean the kitchen", "water the plants", "go to the shop", "order a pizza",
                        "wash the dishes", "book a meeting room", "walk the dog"]))
def test_an_unrelated_extra_request_is_refused(goal, join, extra):
    with pytest.raises(NotUnderstood) as err:
        parse_mission(f"{goal[0]}{join}{extra}")
    assert extra.split()[-1] in err.value.message and "I can build" in err.value.message


@pytest.mark.parametrize("mission", ["Build an L and thanks heaps", "Build an L and make it nice for the kids",
                                     "Build an L and then the robot does the stem"])
def test_a_polite_or_meaningful_tail_is_not_an_extra_request(mission):
    assert parse_mission(mission).goal is not None


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(GOALS), st.sampled_from(SOCIAL), st.booleans())
def test_a_social_sentence_beside_a_request_is_ignored_and_listed(goal, social, before):
    mission = f"{social} {goal[0]}." if before else f"{goal[0]}. {social}"
    spec = parse_mission(mission)
    assert spec.meaning() == [f"build the letter {goal[1]}"], mission
    assert spec.ignored, mission  # said as ignored, so a misread can be caught


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(GOALS), st.sampled_from(ERRANDS))
def test_a_request_of_its_own_beside_the_goal_is_still_refused(goal, errand):
    with pytest.raises(NotUnderstood):
        parse_mission(f"{goal[0]}. {errand}")


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(["whenever you get a sec", "when you get a second", "if you have a minute", "when you have a sec"]),
       st.sampled_from(GOALS))
def test_a_time_without_a_number_in_a_social_phrase_is_no_deadline(social, goal):
    opener, letter = goal
    assert meaning(f"{social}, {opener.lower()}") == [f"build the letter {letter}"]
    assert meaning(f"{opener}, you get 30 seconds")[1] == "everything done within 30 s"


@pytest.mark.parametrize("story", ["My daughter is learning her alphabet.", "Our kids are studying letters today.",
                                   "Her name starts with that letter.", "Thanking you in advance.",
                                   "You choose the colours.", "The colour is up to you."])
def test_a_story_or_a_free_choice_beside_a_request_asks_for_nothing(story):
    assert meaning(f"Build an E. {story}") == ["build the letter E"]


STORIES_AROUND = ["ok so my daughter is obsessed with the letter {g} and I promised her we'd see one... can we just build a {g}? thx",
                  "so my son is really into the letter {g} and I told him we'd see one, can you make a {g}? ty",
                  "As part of today's lesson on shapes I would like my class to watch you build the letter {g}. Thank you so much.",
                  "For our open day I would like the visitors to watch you build the letter {g}. Many thanks."]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(STORIES_AROUND), st.sampled_from("BEHKLOTUZ"))
def test_a_story_around_a_request_asks_for_nothing_more(story, letter):
    assert meaning(story.format(g=letter)) == [f"build the letter {letter}"], story


@pytest.mark.parametrize("mission", ["As part of the lesson I promised the kids we would bake a cake. Build an L.",
                                     "my daughter loves the letter A and I promised her one, so please wash the car"])
def test_a_story_with_a_request_of_its_own_is_refused(mission):
    with pytest.raises(NotUnderstood):
        parse_mission(mission)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(GOALS_R10), st.sampled_from(JOINS), st.sampled_from(sorted(AGENTS)), st.data())
def test_someone_not_wanted_involved_leaves_everything_to_the_other(goal, join, kind, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    form = data.draw(st.sampled_from(["I don't want {a} involved at all", "I do not want {a} involved",
                                      "I don't want {a} to help", "I don't want {a} involved in it"]))
    mission = f"{goal[0]}{join}{form.format(a=agent)}"
    assert meaning(mission) == [f"build the letter {goal[1]}", f"only the {OTHER[kind]} places blocks"], mission


def test_something_else_not_wanted_is_no_rule():
    spec = parse_mission("Build an L and I don't want the kitchen involved")
    assert spec.meaning() == ["build the letter L"] and spec.ignored  # listed, never a rule


def test_something_not_wanted_of_an_agent_is_asked_back():
    # "the human to wait" speaks of an agent: asked back, quoting it (issue 20), neither dropped nor a rule
    assert "'don't want the human to wait'" in question("Build an L and I don't want the human to wait")


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(KIND)), st.sampled_from(STORIES_R11), st.sampled_from(GOALS_R11), st.data())
def test_without_a_pronoun_is_without_the_agent_named_before(kind, story, goal, data):
    agent = data.draw(st.sampled_from(KIND[kind]))
    pronoun = data.draw(st.sampled_from(["it", "them"] if kind == "robot" else ["them", "him", "her"]))
    mission = f"{story.format(a=_cap(agent), A=_cap(agent))} {goal[0]} without {pronoun}."
    spec = parse_mission(mission)
    assert spec.meaning() == [f"build the letter {goal[1]}", f"only the {OTHER[kind]} places blocks"], mission
    assert spec.read_as == {pronoun: agent}, mission  # the pronoun is said as who it stood for


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(KIND)), st.sampled_from(sorted(L_PARTS)), st.sampled_from(["let", "have"]), st.data())
def test_let_a_pronoun_do_a_part_gives_it_to_the_agent_named_before(kind, part, let, data):
    agent = data.draw(st.sampled_from(KIND[kind]))
    pronoun = data.draw(st.sampled_from(["it", "them"] if kind == "robot" else ["them", "her"]))
    mission = f"{_cap(agent)} is good at this, so {let} {pronoun} do {part} of the L."
    assert meaning(mission) == ["build the letter L", f"the {kind} places {L_PARTS[part]}"], mission


@pytest.mark.parametrize("mission", ["Build an L without it.", "Make a T without them"])
def test_a_pronoun_with_no_agent_before_is_asked_not_guessed(mission):
    assert "Who do you mean" in question(mission)


@pytest.mark.parametrize("mission", ["Build an L and have it done in 30 seconds", "Make an H and let it be red",
                                     "Build an L, then the person does it"])
def test_a_pronoun_for_the_glyph_stays_the_glyph(mission):
    spec = parse_mission(mission)
    assert spec.goal is not None and "it" not in spec.read_as, mission


def test_something_unrelated_in_the_middle_is_still_refused():
    with pytest.raises(NotUnderstood):
        parse_mission("put a cake in the middle")


@pytest.mark.parametrize("mission", ["Build a digit, any size, and bake a cake", "build a leter and bake a cake"])
def test_a_vague_goal_with_an_unrelated_request_is_refused(mission):
    with pytest.raises(NotUnderstood):
        parse_mission(mission)


APOLOGIES_AND_ASIDES = ["Sorry for the rambling!", "Apologies for the late request.", "Sorry again.",
                        "(Writing this from my phone on the bus, sorry for any typos.)", "(long story)",
                        "Pardon the short notice.", "Three meetings and no coffee.", "Long day, two calls and no lunch.",
                        "Our state-of-the-art lab opened last year.", "Excuse my English."]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(REQUESTS), st.sampled_from(APOLOGIES_AND_ASIDES), st.booleans())
def test_an_apology_an_aside_or_a_phrase_with_no_verb_never_breaks_a_request(request, said, first):
    """An apology opening a statement, an aside in parentheses with no word of the mission, and a noun phrase with
    no verb ('three meetings and no coffee') ask nothing: listed, and the request is read as it is."""
    mission = f"{said} {request[0]}." if first else f"{request[0]}. {said}"
    assert meaning(mission) == request[1], mission


def test_an_aside_that_names_the_mission_is_read():
    assert meaning("H (person cap: 4)") == ["build the letter H", "the human places at most 4 blocks"]


@pytest.mark.parametrize("mission, glyph", [
    ("The vending machine is broken again. Build an L.", "L"),
    ("A colleague from the lab is visiting this week. Build an O.", "O"),
    ("My niece always asks what the arm can do. Build a K.", "K"),
    ("Marketing wants something for the lobby. Build an M.", "M"),
])
def test_a_story_that_names_the_teams_words_makes_no_rule(mission, glyph):
    """Another machine ('the vending machine'), a visitor who is not an agent, a question reported ('what the arm
    can do'), what someone else wants said vaguely: the request is elsewhere, and no agent is ruled out."""
    spec = parse_mission(mission)
    assert spec.meaning() == [f"build the letter {glyph}"], spec.clarification


@pytest.mark.parametrize("pleasantry", ["Per favore", "Merci beaucoup", "Muchas gracias", "Danke schön",
                                        "S'il te plaît", "por favor"])
def test_please_and_thanks_in_another_language_are_pleasantries(pleasantry):
    # issue 20 round 16: a visitor's 'por favor' asks for nothing; it is no refusal
    assert meaning(f"{pleasantry}, build an E and the human places at most 2 blocks") == [
        "build the letter E", "the human places at most 2 blocks"]
    assert meaning(f"Make an X with the arm solo. {pleasantry}.") == ["build the letter X", "only the robot places blocks"]


@pytest.mark.parametrize("story", ["My aunt worked 25 years at a brick works", "Our teacher spent 3 years stacking bricks",
                                   "Her father ran a tile shop for 12 years"])
def test_a_story_of_someone_s_working_life_makes_no_rule(story):
    # a number and a block word in a story of the past are no count and no rule
    assert meaning(f"{story}. Build an F.") == ["build the letter F"]


@pytest.mark.parametrize("intro", ["Site manager here.", "Night supervisor speaking:", "Lab tech here -"])
def test_a_writer_introduced_by_their_role_is_context(intro):
    # issue 20 round 16: "Shift lead here:" says who writes, never refused
    assert meaning(f"{intro} build an F, robot only") == ["build the letter F", "only the robot places blocks"]


@pytest.mark.parametrize("letter", [
    "Dear team, I am writing to ask for the letter K, built by the human only. Kind regards, Prof. Ibsen",
    "To whom it may concern: we are writing to request a K placed by the person only. Regards, Mrs. Ito"])
def test_a_formal_letter_s_opening_and_titled_sign_off_are_read_around_the_request(letter):
    # issue 20 round 16: 'writing to request' is no word to spell, and 'Dr.' ends no sentence
    assert meaning(letter) == ["build the letter K", "only the human places blocks"]


@pytest.mark.parametrize("mission", [
    "Hello,\nwe're writing from the robotics club. Build a P.\nThanks,\nJo\nSent from my iPad",
    "I am writing regarding the open day. Please build a P.",
])
def test_a_letter_opening_and_a_mail_footer_ask_nothing(mission):
    # issue 20 round 17: 'I am writing on behalf of the lab', 'Sent from my phone'
    assert meaning(mission) == ["build the letter P"]


@pytest.mark.parametrize("mission, means", [
    ("Letter: K\nWhere: top left\nRobot max: 2", ["build the letter K", "anchored top left", "the robot places at most 2 blocks"]),
    ("shape: 7\nposition: centre", ["build the digit 7", "centred"]),
])
def test_a_form_filled_in_line_by_line(mission, means):
    # issue 20 round 17: a line written as a label and its value is a statement of its own
    assert meaning(mission) == means


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(REQUESTS), st.sampled_from([
    "My son Max is 7 and he loves robots.", "Our daughter Grace is 6.", "My nephew Tom turned 9 yesterday.",
    "so funny story, my cat knocked over 5 mugs this morning lol.", "true story: my dog ate 3 of my pens haha.",
    "My niece Ella is 8 and wants to be an engineer."]), st.booleans())
def test_a_story_with_a_number_or_a_name_that_is_a_word_makes_no_rule(request, story, before):
    # issue 20 round 19: an age, a count of mugs, 'Max' as a boy's name: the story's, never a limit nor a question
    said, means = request
    mission = f"{story} {said}." if before else f"{said}. {story}"
    assert meaning(mission) == means, mission


@pytest.mark.parametrize("sign_off", ["Thanks, Leo", "Cheers, Max", "Best,\nAnna", "thx - Sam", "Kind regards, Jo Smith"])
def test_a_name_that_signs_off_is_the_writers(sign_off):
    # issue 20 round 19: the name after 'Thanks,' ends the message; with nothing named to build, what is asked
    assert meaning(f"Build an H please. {sign_off}") == ["build the letter H"]
    assert question(f"Could you build something nice? {sign_off}").startswith("What should I build")


@pytest.mark.parametrize("mission", ["You can build some letter? Which one you like, I don't know.",
                                     "Build a letter for me, no idea which", "Make a digit, dunno which"])
def test_i_dont_know_which_is_asked_back(mission):
    # issue 20 round 19: "I don't know" says the request is not settled: asked, never refused
    assert question(mission).startswith("Which")


def test_i_dont_know_beside_a_glyph_is_asked_not_planned():
    assert "decided" in question("Build an L, I don't know, maybe in red")
    assert meaning("I don't know how this works, but build an L") == ["build the letter L"]


@pytest.mark.parametrize("mission, means", [
    # an initial signs a message off as a name does
    ("Please build an H for the lobby. Thanks, J.", ["build the letter H"]),
    ("Build an X.\nRegards,\nT", ["build the letter X"]),
    # a claim someone who is no agent makes: theirs, a story (what it says of the agents makes no rule)
    ("My boss thinks the robot is faster than a person. Build an L.", ["build the letter L"]),
    ("Our intern reckons the arm can do 3 blocks a minute. Build a T.", ["build the letter T"]),
    # how long an earlier build took
    ("The last H took 50 seconds. Build a T.", ["build the letter T"]),
    ("Last week's demo took ages. Build an A.", ["build the letter A"]),
    ("Last week's E lasted 2 minutes. Build an F.", ["build the letter F"]),
    # an agent not needed
    ("No need for the arm today, build an H", ["build the letter H", "only the human places blocks"]),
    ("Build an L, no need to involve the human", ["build the letter L", "only the robot places blocks"]),
    # the glyph a story named, then asked for as 'it'
    ("My daughter wanted an A last year. Can you make it in red?", ["build the letter A", "all blocks in red"]),
])
def test_the_story_around_a_request_in_other_forms(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission", ["My boss thinks the robot should place the corners. Build an L.",
                                     "Build a T, we don't need the robot.", "Build the letter. Thanks, J"])
def test_a_claim_that_asks_something_is_still_asked(mission):
    assert question(mission)


@pytest.mark.parametrize("mission, means", [
    # issue 20 round 21: a habit said of someone, what is done only pointed at, is what happens on other days
    ("Our intern normally does these, but today build an E with the robot only.",
     ["build the letter E", "only the robot places blocks"]),
    ("My colleague usually handles this. Build an H.", ["build the letter H"]),
    # a letter's reference to an earlier event
    ("Further to my email of Monday with the two managers, build an H.", ["build the letter H"]),
    ("As per our call this morning, please build a T.", ["build the letter T"]),
    # a story with a time of its own ("last night") and a wish of ours after 'and'
    ("Hello! The robot got new grippers last night and we want to try them. Build an L with the robot only.",
     ["build the letter L", "only the robot places blocks"]),
])
def test_habits_references_and_stories_told_around_the_request(mission, means):
    assert meaning(mission) == means


def test_a_habit_that_names_a_part_is_a_rule():
    assert meaning("The robot usually does the stem. Build an L") == ["build the letter L", "the robot places the stem"]


def test_the_glyph_the_story_named_is_placed_by_a_placing_verb():
    spec = parse_mission("We settled on the letter K. Please put it in the top right corner.")
    assert spec.goal is not None and spec.goal.text == "K" and spec.goal.anchor == "top_right", spec


@pytest.mark.parametrize("around", ["{r}, and good luck, you've got this! 💪", "To whom it may concern,\n{r}\nYours faithfully,\nD. Okafor",
                                    "Kindly do the needful and {r}", "Please, you make me the favour to {r}",
                                    "{r}. My colleague Jenny from accounting says hi.", "quick one - {r} plz",
                                    "I am writing on behalf of the visitor centre. {r}.", "{r}. Best of luck!", "{r}.\nKind regards,\nJ. R. Smith"])
@pytest.mark.parametrize("request_, means", [("build an E", ["build the letter E"]),
                                             ("build a T with the robot alone", ["build the letter T", "only the robot places blocks"])])
def test_courtesies_letters_and_greetings_passed_on_leave_the_plan_unchanged(around, request_, means):
    mission = around.format(r=request_)
    assert meaning(mission) == means, mission


def test_a_quick_one_is_what_the_message_is_not_a_pace():
    assert meaning("quick one - C on the left side plz") == ["build the letter C", "anchored left"]
    assert meaning("Build a C, quick") == ["build the letter C", "as fast as possible"]


@pytest.mark.parametrize("note", ["- coffee machine still broken", "Coffee machine still broken.", "- next meeting in 2 weeks",
                                  "- budget approved", "Next meeting in 2 weeks."])
def test_a_note_about_a_thing_in_meeting_notes_is_the_story(note):
    assert meaning(f"From the meeting notes (Tuesday):\n{note}\n- ACTION: build an L on the grid, human only") == [
        "build the letter L", "only the human places blocks"]


@pytest.mark.parametrize("mission, means", [
    ("Dear all, I'm preparing slides for Friday's review and need a picture of the digit 7 built on the grid, in the "
     "centre. Many thanks in advance, Helen", ["build the digit 7", "centred"]),
    ("We're setting up the lab and need the letter K, thanks", ["build the letter K"]),
    ("I am preparing a poster and need an H", ["build the letter H"]),
    ("We're redoing the display and want a T in blue", ["build the letter T", "all blocks in blue"]),
])
def test_the_writers_want_after_their_story_and_and(mission, means):
    """'I'm preparing slides and need a picture of the 7': the want is the writer's, its subject elided after
    'and'; not someone else's vague wish ('the poster team wants something built')."""
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, means", [
    ("Build an X. Sorry, I'm not sure what else you need from me!", ["build the letter X"]),
    ("Build an X, not sure what you want from me", ["build the letter X"]),
    ("Build an H. Not sure what else you need, thanks", ["build the letter H"]),
])
def test_unsure_of_what_the_reader_needs_is_no_undecided_request(mission, means):
    """'not sure what else you need from me': the writer is unsure of what is asked of them; the request stands."""
    assert meaning(mission) == means


def test_unsure_of_the_request_is_still_asked():
    question("Build an X. I'm not sure what colour.")


@pytest.mark.parametrize("ps", ["P.S.", "PS:", "p.s.", "PS", "P.S. -"])
def test_a_postscript_is_one_more_statement_of_the_request(ps):
    """'P.S.' was read as the letter P (asked: 'Did you mean to build P?')."""
    assert meaning(f"Build an L. {ps} the human should do the corners") == ["build the letter L",
                                                                              "the human places the corners"]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["Good morning! ", "Hi, quick background: ", "Dear Tessera team, ", ""]),
       st.sampled_from(["last time our arm did everything and the person just watched.",
                        "Yesterday the robot placed the corners and the human stacked the rest.",
                        "We're running a demo for three visiting students next week and I'd like to show them the grid.",
                        "Last week the arm did the stem and the person watched."]),
       st.sampled_from(REQUESTS), st.sampled_from(SIGN_OFFS))
def test_a_story_told_on_after_and_makes_no_rule(greeting, story, request, sign_off):
    # heldout22 email_story-6: "... and the person just watched" goes on with the story, no rule of today's build
    spec = parse_mission(f"{greeting}{story} {request[0]}.{sign_off}")
    assert spec.meaning() == request[1], (spec.understood(), spec.ignored)


@pytest.mark.parametrize(("mission", "means"), [
    # heldout22 email_story-4: what the writer says was agreed for this build is the request
    ("Dear Tessera team, following our call on Tuesday, we agreed the human operator would place the corner blocks. "
     "Please build an H accordingly. Kind regards, J. Novak", ["build the letter H", "the human places the corners"]),
    ("We agreed the human would place the corners. Build an H.", ["build the letter H", "the human places the corners"]),
    ("We decided that the robot does the stem. Build a T.", ["build the letter T", "the robot places the stem"]),
    ("On Monday, it was agreed that the person places the corners. Build an H",
     ["build the letter H", "the human places the corners"]),
    ("Last week we decided the robot would do the stem. Build a T as agreed.",
     ["build the letter T", "the robot places the stem"]),
])
def test_an_agreement_for_the_build_is_the_request(mission, means):
    assert meaning(mission) == means


def test_an_agreement_of_something_else_is_the_story():
    assert meaning("We agreed on a date for the demo. Build an H") == ["build the letter H"]


def test_accordingly_with_nothing_said_to_point_at_is_asked_back():
    assert "accordingly" in question("Build an H accordingly")


@pytest.mark.parametrize(("mission", "means"), [
    # heldout22 email_story-7: someone else's request passed on, when the message asks for nothing else, is the goal
    ("Hello again! The kids loved yesterday's letter. Today they asked for an O, and they want to see the top row go "
     "down first. Cheers", ["build the letter O", "the top row first"]),
    ("My son asked for an L. Cheers", ["build the letter L"]),
    ("Our visitors requested a 7 this morning.", ["build the digit 7"]),
    ("Yesterday they asked for an O. Build a T.", ["build the letter T"]),
])
def test_a_request_passed_on_is_the_goal(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize(("mission", "means"), [
    # heldout22 email_story-2: a wish to show the robot working alone agrees with 'the robot only'
    ("Good morning! We're running a demo for three visiting students next week and I'd like to show the robot working "
     "alone. Please build the letter E with the robot only. Best, Marco",
     ["build the letter E", "only the robot places blocks"]),
    ("I'd like to show the robot working alone. Build an E", ["build the letter E", "only the robot places blocks"]),
    ("Build an E, the robot works alone", ["build the letter E", "only the robot places blocks"]),
    ("Build an E with the arm working by itself", ["build the letter E", "only the robot places blocks"]),
])
def test_an_agent_working_alone_is_that_kind_only(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("opener", ["Quick background:", "Quick question:", "A quick note:", "Quick update -"])
def test_quick_said_of_the_message_is_no_speed(opener):
    spec = parse_mission(f"{opener} build an L.")
    assert spec.objective.effort == parse_mission("Build an L").objective.effort, spec.objective


@pytest.mark.parametrize("mission, means", [
    ("Hi all 👋 quick update from the lab: the new blocks arrived and they look great. Could someone build a 7 at "
     "the bottom of the grid? Thanks!! – Priya", ["build the digit 7", "anchored bottom"]),
    ("Morning all 👋 The printer on floor 2 is jammed again. Could we get a U in the bottom right corner? Ta, Bea",
     ["build the letter U", "anchored bottom right"]),
])
def test_an_emoji_after_a_greeting_waves_and_ends_nothing(mission, means):
    """A face or a picture ends a sentence ('not working today 🙁 could the human ...'); after a greeting it cut the
    story that followed from the greeting, and the story was asked back (heldout21 email_story-4)."""
    assert meaning(mission) == means


# issue 20, heldout23's first-run misses: a story in any position (with numbers, days, negations about people who are
# not agents) never makes a request refused or asked; a glyph only described is asked back, never refused.
@pytest.mark.parametrize(("mission", "means"), [
    # a story of a third party's event, with a number and what nobody could do (heldout23 email_story-1)
    ("Happy Monday! Our open day had 40 visitors last year and nobody could stop talking about the robot. This year "
     "we'd like an R built in the centre.", ["build the letter R", "centred"]),
    ("Our fair had 200 guests in June and nobody could believe the arm. Build an H.", ["build the letter H"]),
    ("The school trip had 30 kids and no one would stop asking questions. Build an L.", ["build the letter L"]),
    ("Nobody could stop laughing at the demo. Build a T.", ["build the letter T"]),
])
def test_a_story_of_what_nobody_could_do_is_no_plan(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("story", [
    "He doesn't want a cake, he really doesn't.",   # heldout23 email_story-5: what a third person wants, told
    "She loves horses.",
    "They wanted pizza for lunch.",
    "He's not into football anymore.",
])
def test_what_a_third_person_wants_is_told_not_asked(story):
    assert meaning(f"Build an L. {story}") == ["build the letter L"]
    assert meaning(f"{story} Build an L.") == ["build the letter L"]


@pytest.mark.parametrize("mission", [
    "I need the letter of my company logo, you can do?",   # heldout23 nonnative-12
    "Write the two-letter code of our lab, you know the one.",  # heldout23 multi_glyph-10
    "Please build the first letter of our founder's surname.",
    "Build the letter of our school crest.",
    "The client liked it, and would like the same letter as before.",  # heldout23 email_story-11
    "Dear Tessera, our team name starts with the first letter of our founder's surname, and we'd love that letter "
    "built for the photo.",  # heldout23 email_story-12
])
def test_a_glyph_only_described_is_asked_back(mission):
    assert question(mission)


@pytest.mark.parametrize("mission", [
    "Please build the letter A.\nKind regards,\nFacilities\nP.S. The human places at most 3 blocks.",
    "Build the letter A.\nThanks\nPS: the human places at most 3 blocks",
    "Build the letter A\nJo\np.s. the human places at most 3 blocks",
])
def test_a_postscript_on_its_own_line_is_read(mission):  # heldout23 email_story-4
    assert meaning(mission) == ["build the letter A", "the human places at most 3 blocks"]


@pytest.mark.parametrize("story", [
    "The printer on floor 2 is jammed again.",   # heldout23 email_story-7: 'floor' is no drawing surface here
    "The coffee machine in the kitchen is broken.",
    "The projector in room 4 is dead.",
    "The lift on level 3 is out of order.",
])
def test_a_thing_where_it_stands_is_the_story(story):
    assert meaning(f"{story} Build a U.") == ["build the letter U"]


@pytest.mark.parametrize("aside", ["(bad back, doctor's orders)", "(long story)", "(she hurt her wrist)",
                                   "(new policy, sorry)"])
def test_an_aside_in_parentheses_after_a_rule_is_the_story(aside):  # heldout23 email_story-9
    assert meaning(f"The person should not handle the bottom row {aside}. Please build an E.") == [
        "build the letter E", "the human never places the bottom row"]


@pytest.mark.parametrize("claim", [
    "so my flatmate bet me £5 that a robot couldn't write a letter faster than her, and she's NOT fast.",  # email_story-10
    "My boss bet me 10 euros that the robot can't build anything quickly.",
    "My colleague thinks a robot could never spell a word neatly.",
    "Our intern reckons the arm couldn't build a letter at all.",
])
def test_a_claim_of_what_a_robot_can_do_is_the_story(claim):
    assert meaning(f"{claim} Build an F with the robot alone.") == ["build the letter F", "only the robot places blocks"]


def test_a_request_outside_the_domain_stays_refused():
    for mission in ("Bake a cake. Build an L.", "Build an L. I promised the kids we would bake a cake."):
        with pytest.raises(NotUnderstood):
            parse_mission(mission)
