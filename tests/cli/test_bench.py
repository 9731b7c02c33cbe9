"""The benchmarks print their figures with FLOP counts against a measured matmul peak."""

import json

import pytest
import torch

from m2l_l2m.cli.main import main
from m2l_l2m.perf.flops import ceiling, count_flops, efficiency, matmul_peak_gflops, products_ceiling


def test_flop_count_of_known_products_and_layer_norm():
    a, b = torch.randn(3, 5), torch.randn(5, 7)
    _, flops = count_flops(lambda: a @ b)
    assert flops == 2 * 3 * 5 * 7
    gru = torch.nn.GRU(4, 6, batch_first=True)
    _, flops = count_flops(lambda: gru(torch.randn(2, 3, 4)))
    assert flops == 2 * 2 * 3 * (4 * 18 + 6 * 18)  # input and recurrent products of 3 gates per step
    _, flops = count_flops(lambda: torch.nn.functional.layer_norm(torch.randn(4, 10), (10,)))
    assert flops == 5 * 40


def test_products_ceiling_replays_exactly_the_products_run():
    a, b, bias = torch.randn(3, 5), torch.randn(7, 5), torch.randn(7)
    x, y = torch.randn(2, 4, 6), torch.randn(2, 6, 3)
    gru = torch.nn.GRU(4, 6, batch_first=True)

    def work():  # an addmm with a transposed weight, a bmm, element-wise work (not a product), a GRU
        torch.nn.functional.linear(a, b, bias).relu()
        torch.bmm(x, y)
        gru(torch.randn(2, 3, 4))

    measured = products_ceiling(work, repeats=2)
    gru_flops = 2 * 2 * 3 * (4 * 18 + 6 * 18)
    assert measured["products_flops"] == 2 * 3 * 5 * 7 + 2 * 2 * 4 * 6 * 3 + gru_flops == count_flops(work)[1]
    assert measured["flops"] == measured["products_flops"]  # the same run counted (no layer norm here)
    assert measured["products"] >= 3 and measured["products_s"] > 0
    big = torch.randn(256, 256)
    flops, keys = ceiling(lambda: torch.nn.functional.layer_norm(big @ big, (256,)), items=10, peak_gflops=1.0)
    assert keys["products"] == 1 and keys["products_flops"] == 2 * 256**3
    assert flops == 2 * 256**3 + 5 * 256**2  # all FLOPs, the layer norm's included
    assert keys["ceiling_items_per_s"] == pytest.approx(10 / keys["products_s"], rel=0.05)
    assert keys["products_peak_fraction"] == pytest.approx(keys["products_gflops"], rel=0.01)  # peak 1 GFLOP/s


def test_efficiency_keys_and_peak():
    assert efficiency(2_000_000_000, 0.5, 8.0) == {
        "flops": 2_000_000_000,
        "achieved_gflops": 4.0,
        "peak_gflops": 8.0,
        "peak_fraction": 0.5,
    }
    assert matmul_peak_gflops(size=128, repeats=2) > 0


def assert_ceiling_is_the_products_time(result: dict, items: int) -> None:
    """The ceiling keys say what the products alone allow: their FLOPs are part of the run's and the
    ceiling is the items over the products' own time. Whether that beats the whole run's measured
    speed is a timing race on a loaded machine (both are timed, at different moments), so it is not
    asserted; the fractions of the peak are rounded to 0.1 % and read 0.0 under load."""
    assert 0 < result["products_flops"] <= result["flops"]
    assert result["ceiling_items_per_s"] == pytest.approx(items / result["products_s"], rel=0.02, abs=0.1)
    assert result["products_peak_fraction"] >= 0


def test_bench_decode_reports_lean_plain_and_flops(capsys):
    assert main(["bench", "decode", "--json", "--batch", "6", "--steps", "5", "--max-length", "4",
                 "--single-items", "2", "--repeats", "1"]) == 0  # fmt: skip
    result = json.loads(capsys.readouterr().out)
    assert result["same_hypotheses"] is True and result["items"] == 6
    assert result["many_same_hypotheses"] is True and result["many_batch"] == 3  # one batch: cut in two
    for key in (
        "items_per_s",
        "plain_items_per_s",
        "lean_speedup",
        "many_items_per_s",
        "many_speedup",
        "single_items_per_s",
        "batching_speedup",
        "flops",
        "achieved_gflops",
        "peak_gflops",
        "peak_fraction",
        "items_per_s_per_peak_gflops",
        "products_s",
        "products_peak_fraction",
        "ceiling_items_per_s",
    ):
        assert result[key] >= 0 if key.endswith("fraction") else result[key] > 0, key
    assert_ceiling_is_the_products_time(result, items=6)
    # per description: the encoder, then 4 steps of the decoder's products (the first once per input)
    assert result["flops_per_item"] > 4 * 2 * 256 * 1344


def test_bench_decode_on_a_checkpoint_needs_motions(capsys):
    assert main(["bench", "decode", "--ckpt", "x.ckpt"]) == 2
    assert "--ckpt needs --motions" in capsys.readouterr().err


@pytest.mark.slow
def test_bench_train_m2l_reports_both_batchings_and_the_epoch_projection(capsys):
    assert main(["bench", "train", "--task", "m2l", "--json", "--batch", "4", "--batches", "1"]) == 0
    result = json.loads(capsys.readouterr().out)
    for scheme in ("random", "bucketed"):
        r = result[scheme]
        # a fraction of the peak (rounded to 0.1 %: 0.0 on a machine loaded by other jobs)
        assert r["samples_per_s"] > 0 and r["flops"] > 0 and r["achieved_gflops"] > 0 and 0 <= r["peak_fraction"] < 1
        assert_ceiling_is_the_products_time(r, items=4)
        per_s = r["samples_per_s"]  # rounded to 0.1: the bounds of what it was before rounding
        assert 49496 / (per_s + 0.05) - 0.05 <= r["kitml_epoch_s"] <= 49496 / (per_s - 0.05) + 0.05
        assert r["paper_100_epochs_h"] == pytest.approx(r["kitml_epoch_s"] * 100 / 3600, abs=0.06)
    assert result["bucketed"]["padding_fraction"] < result["random"]["padding_fraction"]


@pytest.mark.slow
def test_bench_generate_reports_both_likelihoods_and_flops(capsys):
    assert main(["bench", "generate", "--json", "--batch", "2", "--beam", "2", "--samples", "3", "--steps", "4",
                 "--single-items", "1"]) == 0  # fmt: skip
    result = json.loads(capsys.readouterr().out)
    assert result["same_likelihoods"] is True and result["mean_frames"] == 4.0 and result["ln_gru_steps"] == 4
    for key in (
        "items_per_s",
        "single_items_per_s",
        "batching_speedup",
        "direct_likelihood_step_ms",
        "likelihood_speedup",
        "flops",
        "peak_fraction",
        "ceiling_items_per_s",
    ):
        assert result[key] >= 0 if key.endswith("fraction") else result[key] > 0, key


@pytest.mark.slow
def test_bench_generate_on_a_checkpoint_uses_its_sentences(l2m_run, capsys):
    assert main(["bench", "generate", "--json", "--ckpt", str(l2m_run), "--batch", "3", "--beam", "2",
                 "--samples", "2", "--steps", "6", "--single-items", "1"]) == 0  # fmt: skip
    result = json.loads(capsys.readouterr().out)
    assert result["batch"] == 3 and result["model"] == str(l2m_run) and result["same_likelihoods"] is True
    assert 0 <= result["mean_frames"] <= 6  # the smoke model may end its motions at once


@pytest.mark.parametrize("task", ["m2l", "l2m"])
def test_one_benchmark_training_step_of_either_direction_changes_the_weights(task: str):
    """The step that ``bench train`` times runs for both directions (the language-to-motion one
    unpacks the module's losses, which changed when its options were retired)."""
    import numpy as np

    from m2l_l2m.perf.train_bench import _batch, _module, _train_step

    module = _module(task, vocab_size=20).train()
    batch = _batch(np.array([[5, 4], [3, 3]]), 20, torch.Generator().manual_seed(0))
    step = _train_step(module, task)
    before = [p.detach().clone() for p in module.parameters()]
    step(batch)
    assert any(not torch.equal(a, p) for a, p in zip(before, module.parameters()))
