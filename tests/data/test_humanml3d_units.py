"""The export in the published KIT-ML units, and the protocol's guard against features in other
units: the export's block statistics beside the published KIT-ML Mean/Std (tests/fixtures/
kitml-statistics, see PROVENANCE.md), warnings for a scaled copy, none for a real HumanML3D motion
against its own statistics (tests/fixtures/humanml3d-sample)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers import FIXTURES

from m2l_l2m.data.humanml3d_units import block_scales, block_slices, column_means, units_warnings

PUBLISHED_MEAN = np.load(FIXTURES / "kitml-statistics" / "kit_mean.npy")
PUBLISHED_STD = np.load(FIXTURES / "kitml-statistics" / "kit_std.npy")
SAMPLE = FIXTURES / "humanml3d-sample"


def _export(release: Path, out: Path, units: str = "kit") -> Path:
    from m2l_l2m.data.humanml3d_export import export_humanml3d

    return export_humanml3d(release, out, units=units).out


def _assert_published_units(export: Path) -> None:
    """Root height and ric within 15 % of the published Mean, the contact share within 0.03; the
    message names the block that is off."""
    made, published = block_scales(np.load(export / "Mean.npy")), block_scales(PUBLISHED_MEAN)
    for block in ("root height", "ric"):
        ratio = made[block] / published[block]
        assert 0.85 <= ratio <= 1.15, f"{block}: {made[block]:.4g} against the published {published[block]:.4g}"
    gap = made["foot contacts"] - published["foot contacts"]
    assert abs(gap) <= 0.03, f"foot contacts: {made['foot contacts']:.3f} against {published['foot contacts']:.3f}"


@pytest.mark.slow
def test_the_kit_units_export_has_the_published_block_statistics(tiny_release, tmp_path: Path):
    kit = _export(tiny_release, tmp_path / "kit")
    _assert_published_units(kit)
    assert units_warnings(np.load(kit / "Mean.npy"), PUBLISHED_MEAN) == []
    physical = _export(tiny_release, tmp_path / "physical", "physical")  # a 1.75 m body, 0.894 m/s contacts
    ratio = block_scales(np.load(physical / "Mean.npy"))["root height"] / block_scales(np.load(kit / "Mean.npy"))[
        "root height"]  # fmt: skip
    assert 1.6 < ratio < 1.9  # the synthetic subjects are 1.55 to 1.95 m tall
    assert block_scales(np.load(physical / "Mean.npy"))["foot contacts"] > 0.5


@pytest.mark.slow
def test_a_kit_sized_corpus_exports_with_the_published_block_statistics(tmp_path: Path):
    from m2l_l2m.data.synthetic.release import ensure_release

    _assert_published_units(_export(ensure_release("kit", 0, tmp_path / "data"), tmp_path / "kit"))


def test_the_guard_warns_on_a_scaled_copy_naming_the_block_and_the_factor(tiny_release, tmp_path: Path):
    kit = _export(tiny_release, tmp_path / "kit")
    mean = np.load(kit / "Mean.npy")
    cuts = block_slices(len(mean))
    scaled = mean.astype(np.float64).copy()
    for block in ("root height", "ric", "root linear velocity", "local velocities"):
        scaled[cuts[block]] *= 1.7  # every position and velocity 1.7x: a 1.75 m body
    lines = units_warnings(scaled, mean)
    assert [line.split(" is ")[0].split("' ")[1] for line in lines] == ["root height", "ric"]
    assert all("1.70x the evaluator's Mean" in line for line in lines)
    assert units_warnings(mean * 1.4, mean) == []  # within the factor of 1.5
    contacts = mean.astype(np.float64).copy()
    contacts[cuts["foot contacts"]] = 0.7
    (line,) = units_warnings(contacts, mean)
    assert line.startswith("the generated motions' foot contacts mark 70.0% of frames")
    assert units_warnings(np.zeros(10), np.zeros(10)) == []  # not Guo's layout: nothing to say
    assert units_warnings(scaled, np.zeros_like(mean)) == []  # a Mean of zeros: no statistics


def test_the_guard_reports_nothing_on_a_real_humanml3d_motion_against_its_own_statistics():
    features = np.load(SAMPLE / "new_joint_vecs" / "012314.npy")
    mean = np.load(SAMPLE / "Mean.npy")
    assert features.shape == (170, 263) and mean.shape == (263,)
    assert units_warnings(column_means([features]), mean) == []
    larger = features.astype(np.float64).copy()
    cuts = block_slices(263)
    for block in ("root height", "ric"):
        larger[:, cuts[block]] *= 2.0  # the same motion on a body twice as large
    assert len(units_warnings(column_means([larger]), mean)) == 2


def test_block_slices_follow_guos_layout_and_refuse_other_widths():
    cuts = block_slices(251)
    assert (cuts["ric"].start, cuts["ric"].stop) == (4, 64)
    assert (cuts["local velocities"].start, cuts["local velocities"].stop) == (184, 247)
    assert block_slices(263)["foot contacts"] == slice(259, 263)
    with pytest.raises(ValueError, match="not Guo et al.'s layout"):
        block_slices(250)
    with pytest.raises(ValueError, match="no frames"):
        column_means([])


def test_an_unknown_convention_is_refused(tiny_release, tmp_path: Path):
    from m2l_l2m.errors import UsageError

    with pytest.raises(UsageError, match="units must be one of kit, physical, got 'metres'"):
        _export(tiny_release, tmp_path / "x", "metres")
