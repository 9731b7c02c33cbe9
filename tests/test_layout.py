"""The suite's own layout: pytest imports each test file by its basename (the test folders are no
packages), so two test files of one name stop the whole suite at collection."""

from collections import defaultdict
from pathlib import Path

TESTS = Path(__file__).resolve().parent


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
