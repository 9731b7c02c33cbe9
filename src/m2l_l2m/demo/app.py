"""The demo page (Gradio): a Generate tab (sentence -> ranked animated motions) and a Describe tab
(motion file -> ranked descriptions). Everything it shows comes from :class:`DemoService`."""

from __future__ import annotations

from typing import Any

from m2l_l2m.demo.service import MAX_UPLOAD_BYTES, MAX_WIDTH, DemoService, DescribeAnswer, GenerateAnswer

INSTALL_HINT = 'the demo needs Gradio: pip install "m2l_l2m[demo]" (or `make setup`)'
EXAMPLE_SENTENCES = (
    "a person walks forward slowly",
    "someone waves with the right hand",
    "a person jumps forward",
    "the subject kicks with the left leg",
    "a man squats down",
)


def require_gradio():  # noqa: ANN201
    """The gradio module, or an ImportError with the one-line install command."""
    try:
        import gradio
    except ImportError as err:
        raise ImportError(INSTALL_HINT) from err
    return gradio


def _generate_outputs(answer: GenerateAnswer) -> tuple[str, list[tuple[str, str]], str | None]:
    """(the message with a table of the ranks, the gallery's (GIF, caption) pairs, the zip of MMM files)."""
    message = answer.message
    if answer.motions:
        lines = [f"{len(answer.motions)} motions in {answer.seconds:.1f} s" + (f". {message}" if message else ""), "",
                 "| rank | log-likelihood | seconds | described again as |", "|---:|---:|---:|---|"]  # fmt: skip
        for m in answer.motions:
            lines.append(f"| {m.rank} | {m.log_likelihood:.1f} | {m.seconds:.1f} | {m.description or ''} |")
        message = "\n".join(lines)
    gallery = [(str(m.animation), m.caption) for m in answer.motions]
    return message, gallery, str(answer.archive) if answer.archive else None


def _describe_outputs(answer: DescribeAnswer) -> tuple[str, list[list[Any]], str | None, str]:
    rows = [[k, text, round(lp, 2)] for k, (text, lp) in enumerate(answer.descriptions, start=1)]
    truth = ""
    if answer.annotations:
        truth = "**The corpus's annotations of this motion:**\n\n" + "\n".join(f"- {a}" for a in answer.annotations)
    message = answer.message or f"{answer.motion_id}: {len(rows)} descriptions in {answer.seconds:.1f} s"
    return message, rows, str(answer.animation) if answer.animation else None, truth


def build_app(service: DemoService):  # noqa: ANN201
    """The page's Blocks; endpoints ``/generate`` (sentence, width, seed) and ``/describe``
    (file, corpus motion ID, width)."""
    gr = require_gradio()

    def generate(sentence: str, width: float, seed: float):  # noqa: ANN202
        return _generate_outputs(service.generate(sentence, int(width), int(seed or 0)))

    def describe(upload: Any, corpus_id: str | None, width: float):  # noqa: ANN202
        path = upload if isinstance(upload, str) or upload is None else getattr(upload, "name", None)
        return _describe_outputs(service.describe(path, corpus_id or None, int(width)))

    choices = service.corpus_choices()
    with gr.Blocks(title="m2l_l2m: human motion and language", analytics_enabled=False) as app:
        gr.Markdown("# m2l_l2m: human motion ⇄ language\nDeep recurrent sequence-to-sequence models "
                    "(Plappert, Mandery, Asfour). Stick figures: left side blue, right side red, the "
                    "pelvis path green.")  # fmt: skip
        with gr.Tab("Generate: sentence → motions"):
            with gr.Row():
                sentence = gr.Textbox(label="Sentence", placeholder=EXAMPLE_SENTENCES[0], scale=4)
                width = gr.Slider(1, MAX_WIDTH, value=5, step=1, label="Beam width (motions)", scale=2)
                seed = gr.Number(value=0, precision=0, label="Seed", scale=1)
            run = gr.Button("Generate", variant="primary", interactive=service.l2m is not None)
            message = gr.Markdown(elem_id="generate-message")
            gallery = gr.Gallery(label="Ranked motions (log-likelihood, round-trip description)", columns=5,
                                 object_fit="contain", elem_id="generate-gallery")  # fmt: skip
            archive = gr.File(label="The motions as MMM XML files (zip)")
            gr.Examples([[s] for s in EXAMPLE_SENTENCES], inputs=[sentence])
            run.click(generate, [sentence, width, seed], [message, gallery, archive], api_name="generate")
            sentence.submit(generate, [sentence, width, seed], [message, gallery, archive], api_name=False)
        with gr.Tab("Describe: motion → sentences"):
            with gr.Row():
                upload = gr.File(label=f"An MMM motion file (.xml, at most {MAX_UPLOAD_BYTES // 2**20} MiB)",
                                 file_types=[".xml"], type="filepath")  # fmt: skip
                pick = gr.Dropdown(choices=choices, value=None, label="or a motion of the training corpus")
                d_width = gr.Slider(1, MAX_WIDTH, value=5, step=1, label="Beam width (descriptions)")
            d_run = gr.Button("Describe", variant="primary", interactive=service.m2l is not None)
            d_message = gr.Markdown(elem_id="describe-message")
            with gr.Row():
                animation = gr.Image(label="The motion", type="filepath")
                table = gr.Dataframe(headers=["rank", "description", "log p"], label="Ranked descriptions")
            truth = gr.Markdown()
            if choices:
                gr.Examples([[None, c[1]] for c in choices[:4]], inputs=[upload, pick])
            d_run.click(describe, [upload, pick, d_width], [d_message, table, animation, truth], api_name="describe")
    return app
