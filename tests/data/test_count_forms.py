"""The count forms set (tests/fixtures/language/count_forms.json, written for the project: see
PROVENANCE.md): every sentence names the count the scoring reader reads, the forms the grammar
never writes stay out of it, and the per-form shares of the diagnostic."""

import json

from helpers import FIXTURES

from m2l_l2m.data.synthetic.spec import COUNTED_KINDS
from m2l_l2m.data.synthetic.wording import grammar_words
from m2l_l2m.evaluation.count_reading import read_count
from m2l_l2m.research.count_forms import form_shares

FORMS = json.loads((FIXTURES / "language" / "count_forms.json").read_text())


def test_every_sentence_names_its_count_in_its_form_for_a_counted_kind():
    assert len(FORMS) >= 35 and len({f["form"] for f in FORMS}) == 7
    for entry in FORMS:
        assert read_count(entry["text"]) == entry["count"] and entry["kind"] in COUNTED_KINDS, entry


def test_the_grammar_writes_none_of_the_new_count_words():
    assert {"thrice", "couple", "row", "successive", "consecutive", "repetitions", "reps"} & grammar_words() == set()


def test_form_shares_count_the_input_and_the_motion_per_form():
    rows = [{"form": "a", "kind": "wave", "judged": "wave", "count": 2, "input": 2, "counted": 2, "frames": 30,
             "recorded_frames": 40.0},
            {"form": "a", "kind": "wave", "judged": "wipe", "count": 3, "input": None, "counted": 2, "frames": 50,
             "recorded_frames": 50.0},
            {"form": "b", "kind": "bow", "judged": "bow", "count": 4, "input": 4, "counted": 4, "frames": 10,
             "recorded_frames": None}]  # fmt: skip
    a = {"n": 2, "input_reads": 0.5, "repeats": 0.5, "fewer": 0.5, "more": 0.0, "read_repeats": 1.0,
         "length_ratio": 0.875, "kind_right": 0.5}  # fmt: skip
    b = {"n": 1, "input_reads": 1.0, "repeats": 1.0, "fewer": 0.0, "more": 0.0, "read_repeats": 1.0,
         "length_ratio": None, "kind_right": 1.0}  # fmt: skip
    every = {"n": 3, "input_reads": 0.6667, "repeats": 0.6667, "fewer": 0.3333, "more": 0.0, "read_repeats": 1.0,
             "length_ratio": 0.875, "kind_right": 0.6667}  # fmt: skip
    assert form_shares(rows) == {"a": a, "b": b, "all": every}
    unread = form_shares([{"form": "c", "count": 2, "input": None, "counted": 3, "frames": 9}])["c"]
    assert unread["more"] == 1.0 and unread["read_repeats"] is None and unread["kind_right"] is None
    uncounted = form_shares([{"form": "d", "count": 2, "input": 2, "counted": None, "frames": 9}])["d"]
    assert uncounted["repeats"] == uncounted["fewer"] == uncounted["more"] == 0.0
