"""The research diagnostics' shared command line: positional arguments, flags, options and
KEY=VALUE generation settings, with a usage line for a bad one."""

import pytest

from m2l_l2m.research.runs import parse_arguments, parse_setting

USAGE = "python -m m2l_l2m.research.x RUN [SPLIT] [--by-speed] [--pace-scale F] [KEY=VALUE ...]"


def parse(argv):
    return parse_arguments(argv, USAGE, (1, 2), flags=("--by-speed",), options={"--pace-scale": (float, 1.0)},
                           settings=True)  # fmt: skip


def test_settings_parse_to_numbers_booleans_or_words():
    assert parse_setting("repeat_penalty=2") == ("repeat_penalty", 2)
    assert parse_setting("top_p=0.8") == ("top_p", 0.8)
    assert parse_setting("strategy=beam") == ("strategy", "beam")
    assert parse_setting("shared_noise=true") == ("shared_noise", True)
    for bad in ("beam", "=3"):
        with pytest.raises(ValueError, match="KEY=VALUE"):
            parse_setting(bad)


def test_a_command_line_with_everything():
    args = parse(["run", "train", "--pace-scale", "0.67", "--by-speed", "strategy=beam", "top_p=1.0"])
    assert args.positional == ["run", "train"]
    assert args.flags == {"by_speed"}
    assert args.options == {"pace_scale": 0.67}
    assert args.settings == {"strategy": "beam", "top_p": 1.0}
    plain = parse(["run"])
    assert (plain.positional, plain.flags, plain.options, plain.settings) == (["run"], set(), {"pace_scale": 1.0}, {})


@pytest.mark.parametrize("bad, problem", [
    ([], "0 arguments, 1 to 2 expected"),
    (["a", "b", "c"], "3 arguments"),
    (["run", "--pace-scale"], "--pace-scale takes one float value"),
    (["run", "--pace-scale", "fast"], "--pace-scale takes one float value"),
    (["run", "--fast"], "unknown option --fast"),
])  # fmt: skip
def test_a_bad_command_line_prints_the_usage_and_what_is_wrong(bad, problem, capsys):
    assert parse(bad) is None
    err = capsys.readouterr().err
    assert err.startswith(f"usage: {USAGE}\n") and problem in err


def test_without_settings_an_equals_sign_is_a_positional_argument():
    args = parse_arguments(["a=b"], "x A", (1, 1))
    assert args.positional == ["a=b"] and args.settings == {}
