"""Is an export in the units of the published KIT-ML files? Its ``Mean.npy``/``Std.npy`` block by
block beside the published KIT-ML statistics (Guo et al.'s, as MDM ships them).

    python -m m2l_l2m.research.export_units EXPORT_DIR [PUBLISHED_MEAN PUBLISHED_STD]

The published files default to ``../shared/data/kitml-sample/mdm-dataset/kit_{mean,std}.npy``.
Per block the mean of its columns' absolute means and the mean of its stds; the guarded blocks'
factors (:mod:`m2l_l2m.data.humanml3d_units`) and any units warning follow the table.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from m2l_l2m.data.humanml3d_units import block_scales, block_slices, units_warnings

PUBLISHED = Path("../shared/data/kitml-sample/mdm-dataset")


def export_units(export: Path, mean_path: Path, std_path: Path) -> dict[str, Any]:
    """``{"rows": [{"block", "published_mean", "export_mean", "published_std", "export_std"}],
    "warnings": [...]}`` of an export folder against the published statistics."""
    mean, std = np.load(export / "Mean.npy"), np.load(export / "Std.npy")
    published_mean, published_std = np.load(mean_path), np.load(std_path)
    if mean.shape != published_mean.shape:
        raise ValueError(f"{export}: {mean.shape[0]} features, the published statistics {published_mean.shape[0]}")
    made, expected = block_scales(mean), block_scales(published_mean)
    rows = [{"block": block, "published_mean": expected[block], "export_mean": made[block],
             "published_std": float(published_std[cut].mean()), "export_std": float(std[cut].mean())}
            for block, cut in block_slices(len(mean)).items()]  # fmt: skip
    return {"rows": rows, "warnings": units_warnings(mean, published_mean)}


def main(argv: list[str] | None = None) -> int:
    from m2l_l2m.research.runs import parse_arguments

    args = parse_arguments(argv, "python -m m2l_l2m.research.export_units EXPORT_DIR [PUBLISHED_MEAN PUBLISHED_STD]",
                           (1, 3))  # fmt: skip
    if args is None or len(args.positional) == 2:
        return 2
    export, *published = (Path(p) for p in args.positional)
    result = export_units(export, *(published or [PUBLISHED / "kit_mean.npy", PUBLISHED / "kit_std.npy"]))
    print("| block | published Mean | export Mean | ratio | published Std | export Std |")
    print("|---|---:|---:|---:|---:|---:|")
    for r in result["rows"]:
        ratio = r["export_mean"] / r["published_mean"] if r["published_mean"] else float("nan")
        print(f"| {r['block']} | {r['published_mean']:.4g} | {r['export_mean']:.4g} | {ratio:.2f} | "
              f"{r['published_std']:.4g} | {r['export_std']:.4g} |")  # fmt: skip
    for line in result["warnings"]:
        print(f"warning: {line}")
    return 1 if result["warnings"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
