"""Every ``m2l`` command shows an example in its ``--help``, and the example parses."""

import shlex

import pytest

from m2l_l2m.cli.examples import EXAMPLES, leaf_parsers
from m2l_l2m.cli.main import build_parser


def test_every_command_has_an_example_in_its_help():
    commands = leaf_parsers(build_parser())
    missing = [path for path, parser in commands.items() if "example" not in (parser.epilog or "").lower()]
    assert missing == []
    assert set(EXAMPLES) <= set(commands)


@pytest.mark.parametrize("path", sorted(EXAMPLES))
def test_each_example_parses(path: str):
    words = shlex.split(EXAMPLES[path])
    assert words[0] == "m2l" and " ".join(words[1 : 1 + len(path.split())]) == path
    args = build_parser().parse_args(words[1:])  # argparse exits (SystemExit) on a bad example
    assert callable(args.func)
