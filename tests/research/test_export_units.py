"""The export-units table: an export's Mean/Std beside the published KIT-ML statistics."""

import numpy as np
from helpers import FIXTURES

from m2l_l2m.research.export_units import export_units, main

PUBLISHED = FIXTURES / "kitml-statistics"


def test_the_table_of_an_export_in_other_units(tmp_path, capsys):
    mean = np.load(PUBLISHED / "kit_mean.npy")
    np.save(tmp_path / "Mean.npy", mean * 1.7)
    np.save(tmp_path / "Std.npy", np.load(PUBLISHED / "kit_std.npy"))
    result = export_units(tmp_path, PUBLISHED / "kit_mean.npy", PUBLISHED / "kit_std.npy")
    rows = {r["block"]: r for r in result["rows"]}
    assert list(rows) == ["root height", "ric", "root linear velocity", "local velocities", "foot contacts"]
    assert abs(rows["root height"]["export_mean"] / rows["root height"]["published_mean"] - 1.7) < 1e-9
    assert rows["ric"]["export_std"] == rows["ric"]["published_std"]
    assert len(result["warnings"]) == 2  # root height and ric; the contacts 3.0 % against 1.8 %
    assert main([str(tmp_path), str(PUBLISHED / "kit_mean.npy"), str(PUBLISHED / "kit_std.npy")]) == 1
    out = capsys.readouterr().out
    assert "| root height | 559.6 | 951.4 | 1.70 |" in out and out.count("warning: ") == 2
    assert main([str(tmp_path), "only-a-mean.npy"]) == 2
