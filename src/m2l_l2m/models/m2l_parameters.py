"""The describer's parameters per component, beside the paper's counts (table 1)."""

from __future__ import annotations

from torch import nn

from m2l_l2m.models.m2l import MotionToLanguage
from m2l_l2m.models.parameters import parameter_count

PAPER_PARAMETERS = {"total": 843_456, "without_embedding_and_output": 414_720}


def parameter_report(model: MotionToLanguage) -> dict[str, int]:
    """Trainable parameters per component, and the Keras-equivalent count (one bias per gate).

    torch's GRU carries two bias vectors per gate (input and recurrent), Keras's one, so each GRU
    layer and direction has 3 * units more parameters here than in the paper's count.
    """

    def count(module: nn.Module) -> int:
        return parameter_count(module, trainable_only=True)

    cfg = model.cfg
    extra_bias = 3 * (2 * cfg.encoder_layers * cfg.encoder_units + cfg.decoder_layers * cfg.decoder_units)
    report = {
        "encoder": count(model.encoder),
        "decoder_rnn": sum(count(layer) for layer in model.decoder.layers),
        "embedding": count(model.decoder.embedding),
        "output": count(model.decoder.output),
    }
    if model.decoder.attention is not None:
        report["attention"] = count(model.decoder.attention)
    report["total"] = sum(report.values())
    report["without_embedding_and_output"] = report["encoder"] + report["decoder_rnn"]
    report["second_gru_bias"] = extra_bias
    report["total_keras_equivalent"] = report["total"] - extra_bias
    return report
