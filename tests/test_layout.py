"""The suite's own layout: pytest imports each test file by its basename (the test folders are no
packages), so two test files of one name stop the whole suite at collection; and the package's:
no function over 60 lines."""

import ast
from collections import defaultdict
from pathlib import Path

TESTS = Path(__file__).resolve().parent
PACKAGE = TESTS.parent / "src" / "m2l_l2m"
LONGEST_FUNCTION = 60


def shared_basenames(root: Path) -> dict[str, list[str]]:
    """Basenames of the ``test_*.py`` files under ``root`` that more than one folder holds -> their
    paths relative to ``root``, sorted."""
    where: dict[str, list[str]] = defaultdict(list)
    for path in sorted(root.rglob("test_*.py")):
        where[path.name].append(str(path.relative_to(root)))
    return {name: paths for name, paths in where.items() if len(paths) > 1}


def test_no_two_test_files_share_a_basename():
    assert shared_basenames(TESTS) == {}


def test_the_check_finds_a_shared_basename(tmp_path: Path):
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "test_x.py").write_text("")
    (tmp_path / "a" / "test_y.py").write_text("")
    assert shared_basenames(tmp_path) == {"test_x.py": ["a/test_x.py", "b/test_x.py"]}


def long_functions(root: Path, limit: int = LONGEST_FUNCTION) -> list[str]:
    """``path:name (lines)`` of every function under ``root`` longer than ``limit`` lines."""
    found = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > limit:
                    found.append(f"{path.relative_to(root)}:{node.name} ({lines})")
    return found


def test_no_function_of_the_package_is_over_60_lines():
    assert long_functions(PACKAGE) == []


def test_the_check_finds_a_long_function(tmp_path: Path):
    (tmp_path / "m.py").write_text("def f():\n" + "    x = 1\n" * 61 + "\n\ndef g():\n    pass\n")
    assert long_functions(tmp_path) == ["m.py:f (62)"]
