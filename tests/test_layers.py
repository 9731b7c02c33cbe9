"""The package's layers, read from the source with ast: models know nothing of Lightning, data code
never imports models, and nothing below the LightningModules imports them (or the commands)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "m2l_l2m"
BELOW_LIT = ("data", "models", "decoding", "metrics")
BELOW_CLI = ("evaluation", "perf", "analysis", "lit", "demo")
FORBIDDEN = {
    "data": ("m2l_l2m.models", "m2l_l2m.lit", "m2l_l2m.cli", "m2l_l2m.demo"),  # the DataModule is Lightning's
    "models": ("m2l_l2m.lit", "m2l_l2m.cli", "m2l_l2m.demo", "lightning", "m2l_l2m.decoding"),
    "decoding": ("m2l_l2m.lit", "m2l_l2m.cli", "m2l_l2m.demo", "lightning"),
    "metrics": ("m2l_l2m.lit", "m2l_l2m.cli", "m2l_l2m.demo"),
    # the commands parse, call and print: what they call never imports them
    **{layer: ("m2l_l2m.cli",) for layer in BELOW_CLI},
}


def imported_modules(path: Path) -> set[str]:
    """Every module a file imports, at any depth (function-level imports included)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


@pytest.mark.parametrize("layer", BELOW_LIT + BELOW_CLI)
def test_a_layer_imports_nothing_above_it(layer: str):
    offenders = []
    for path in sorted((PACKAGE / layer).rglob("*.py")):
        for name in imported_modules(path):
            if any(name == f or name.startswith(f + ".") for f in FORBIDDEN[layer]):
                offenders.append(f"{path.relative_to(PACKAGE)} imports {name}")
    assert not offenders, "\n".join(offenders)


def test_the_checker_sees_function_level_imports(tmp_path: Path):
    module = tmp_path / "m.py"
    module.write_text("def f():\n    from m2l_l2m.lit.base import SequenceModule\n    import lightning\n")
    assert imported_modules(module) == {"m2l_l2m.lit.base", "lightning"}
