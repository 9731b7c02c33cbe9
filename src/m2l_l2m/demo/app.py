"""The demo page (Gradio): a Generate tab (sentence -> ranked animated motions) and a Describe tab
(motion file -> ranked descriptions). Everything it shows comes from :class:`DemoService`."""

from __future__ import annotations

from typing import Any

from m2l_l2m.demo.queue import Admission, Refused, Waiting
from m2l_l2m.demo.service import MAX_UPLOAD_BYTES, MAX_WIDTH, DemoService, DescribeAnswer, GenerateAnswer
from m2l_l2m.errors import MissingExtraError

INSTALL_HINT = 'the demo needs Gradio: pip install "m2l_l2m[demo]" (or `make setup`)'
EXAMPLE_SENTENCES = (
    "a person walks forward slowly",
    "someone waves with the right hand",
    "a person jumps forward",
    "the subject kicks with the left leg",
    "a man squats down",
    "a person walks forward and then waves with the right hand",  # two steps: written a clause at a time
)


def require_gradio():  # noqa: ANN201
    """The gradio module.

    :raises MissingExtraError: (an ImportError) with the one-line install command."""
    try:
        import gradio
    except ImportError as err:
        raise MissingExtraError(INSTALL_HINT) from err
    return gradio


def _generate_outputs(answer: GenerateAnswer) -> tuple[str, list[tuple[str, str]], str | None]:
    """(the message with a table of the ranks, the gallery's (GIF, caption) pairs, the zip of MMM files)."""
    message = answer.message
    if answer.motions:
        by = f" by {answer.generator}" if answer.generator else ""
        said = f". {message}" if message else ""
        count = f"{len(answer.motions)} motion{'s' if len(answer.motions) != 1 else ''}"
        lines = [f"{count} in {answer.seconds:.1f} s{by}{said}", "",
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


def _visitor(request: Any) -> str | None:
    """The page session a call comes from (None outside a page)."""
    return getattr(request, "session_hash", None) if request is not None else None


def _handlers(gr: Any, service: DemoService, admission: Admission) -> tuple[Any, Any, Any]:
    """The page's generate, describe and leave functions: each answer waits its turn in ``admission``,
    its visitor told where they stand."""

    def generate(sentence: str, width: float, seed: float, generator: str | None = None,
                 request: gr.Request = None):  # fmt: skip  # noqa: ANN202
        call = lambda: service.generate(sentence, int(width), int(seed or 0), generator or None, _visitor(request))  # noqa: E731
        for step in admission.run(call):
            if isinstance(step, Waiting):
                yield step.message, gr.skip(), gr.skip()
            elif isinstance(step, Refused):
                yield step.message, [], None
            else:
                yield _generate_outputs(step)

    def describe(upload: Any, corpus_id: str | None, width: float, request: gr.Request = None):  # noqa: ANN202
        path = upload if isinstance(upload, str) or upload is None else getattr(upload, "name", None)
        call = lambda: service.describe(path, corpus_id or None, int(width), _visitor(request))  # noqa: E731
        for step in admission.run(call):
            if isinstance(step, Waiting):
                yield step.message, gr.skip(), gr.skip(), gr.skip()
            elif isinstance(step, Refused):
                yield step.message, [], None, ""
            else:
                yield _describe_outputs(step)

    def leave(request: gr.Request) -> None:
        visitor = _visitor(request)
        if visitor is not None:
            service.store.release(visitor)

    for handler in (generate, describe, leave):  # Gradio passes the request by this type, which is local here
        handler.__annotations__["request"] = gr.Request
    return generate, describe, leave


def build_app(service: DemoService, admission: Admission | None = None, cache_minutes: float = 60.0):  # noqa: ANN201
    """The page's Blocks; endpoints ``/generate`` (sentence, width, seed[, generator]) and
    ``/describe`` (file, corpus motion ID, width).

    :param admission: the line of visitors (one answer at a time, two minutes' wait at most when None).
    :param cache_minutes: uploads older than this are removed from Gradio's cache.
    """
    gr = require_gradio()
    # the answers' files are served from the work directory, not copied into Gradio's cache: the
    # service's size and age limits are then the page's whole footprint (uploads aside)
    gr.set_static_paths([str(service.workdir)])
    generate, describe, leave = _handlers(gr, service, admission or Admission())
    names = list(service.generators)
    choices = service.corpus_choices()
    seconds = int(cache_minutes * 60)
    with gr.Blocks(title="m2l_l2m: human motion and language", analytics_enabled=False,
                   delete_cache=(max(seconds // 4, 60), seconds)) as app:  # fmt: skip
        gr.Markdown("# m2l_l2m: human motion ⇄ language\nDeep recurrent sequence-to-sequence models "
                    "(Plappert, Mandery, Asfour). Stick figures: left side blue, right side red, the "
                    "pelvis path green.")  # fmt: skip
        with gr.Tab("Generate: sentence → motions"):
            with gr.Row():
                sentence = gr.Textbox(label="Sentence", placeholder=EXAMPLE_SENTENCES[0], scale=4)
                width = gr.Slider(1, MAX_WIDTH, value=5, step=1, label="Beam width (motions)", scale=2)
                seed = gr.Number(value=0, precision=0, label="Seed", scale=1)
            chooser = gr.Dropdown(names, value=service.default_generator, label="Generator (the default: the best "
                                  "by the measured judge)", visible=len(names) > 1)  # fmt: skip
            run = gr.Button("Generate", variant="primary", interactive=service.l2m is not None)
            message = gr.Markdown(elem_id="generate-message")
            gallery = gr.Gallery(label="Ranked motions (log-likelihood, round-trip description)", columns=5,
                                 object_fit="contain", elem_id="generate-gallery")  # fmt: skip
            archive = gr.File(label="The motions as MMM XML files (zip)")
            gr.Examples([[s] for s in EXAMPLE_SENTENCES], inputs=[sentence])
            inputs, outputs = [sentence, width, seed, chooser], [message, gallery, archive]
            # every call enters the admission's line (it tells visitors where they stand): none waits in Gradio's
            run.click(generate, inputs, outputs, api_name="generate", concurrency_limit=None)
            sentence.submit(generate, inputs, outputs, api_name=False, concurrency_limit=None)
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
            d_run.click(describe, [upload, pick, d_width], [d_message, table, animation, truth], api_name="describe",
                        concurrency_limit=None)  # fmt: skip
        app.unload(leave)
    return app
