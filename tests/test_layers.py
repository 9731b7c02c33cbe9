"""The package's layers, read from the source with ast: models know nothing of Lightning, data code
never imports models, nothing below the LightningModules imports them (or the commands), the library
imports nothing of the pictures and commands of ``analysis/``, and nothing imports the research
diagnostics."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "m2l_l2m"
ABOVE = ("m2l_l2m.lit", "m2l_l2m.cli", "m2l_l2m.demo", "m2l_l2m.analysis", "m2l_l2m.research")
FORBIDDEN = {
    "data": ("m2l_l2m.models", *ABOVE),  # the DataModule is Lightning's
    "models": (*ABOVE, "lightning", "m2l_l2m.decoding"),
    "decoding": (*ABOVE, "lightning"),
    "metrics": ABOVE,
    # evaluation loads the trained modules (lit/), never the pictures or the diagnostics
    "evaluation": ("m2l_l2m.cli", "m2l_l2m.demo", "m2l_l2m.analysis", "m2l_l2m.research"),
    # the commands parse, call and print: what they call never imports them
    "perf": ("m2l_l2m.cli", "m2l_l2m.research"),
    "analysis": ("m2l_l2m.cli", "m2l_l2m.research"),
    "lit": ("m2l_l2m.cli", "m2l_l2m.research", "m2l_l2m.evaluation"),
    "demo": ("m2l_l2m.cli", "m2l_l2m.research"),
    "cli": ("m2l_l2m.research",),
    # the diagnostics sit on top: they may use everything but the commands
    "research": ("m2l_l2m.cli",),
}
TOP_LEVEL = ("checkpoints.py", "errors.py", "jsonfile.py")  # beside the layers: below all but data


def imported_modules(path: Path) -> set[str]:
    """Every module a file imports, at any depth (function-level imports included)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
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


@pytest.mark.parametrize("name", TOP_LEVEL)
def test_the_top_level_modules_import_no_layer_above_data(name: str):
    layers = [f"m2l_l2m.{layer}" for layer in FORBIDDEN if layer != "data"]
    offenders = [n for n in imported_modules(PACKAGE / name) if any(n == f or n.startswith(f + ".") for f in layers)]
    assert not offenders, f"{name} imports {offenders}"


def test_every_subpackage_has_its_rule():
    packages = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert packages - {"conf"} == set(FORBIDDEN)
