"""Where the first step's clause of a caption ends, for the teacher-forced look at EOS."""

from m2l_l2m.research.second_step import first_clause_end


def test_the_first_clause_ends_before_the_connective_of_the_second_step():
    tokens = ["a", "person", "walks", "forward", "slowly", "and", "then", "turns", "to", "the", "left"]
    assert first_clause_end(tokens) == tokens.index("and")
    tokens = ["someone", "first", "waves", "twice", "then", "kicks", "a", "ball"]
    assert first_clause_end(tokens) == tokens.index("then")
    tokens = ["a", "man", "jumps", "forward", "afterwards", "he", "stomps"]
    assert first_clause_end(tokens) == tokens.index("afterwards")
    assert first_clause_end(["a", "person", "walks", "forward"]) is None
