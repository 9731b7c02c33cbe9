"""``m2l demo``: the interactive page (Gradio) over a language-to-motion and a motion-to-language checkpoint."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from m2l_l2m.cli.console import warn

MAKE_TRAIN_ROOT = Path("outputs/make_train")


def newest_make_train_run(task: str, root: Path = MAKE_TRAIN_ROOT) -> Path | None:
    """The newest ``make train`` run folder of ``task`` (m2l or l2m) that has a last checkpoint."""
    runs = sorted(p for p in root.glob(f"*/{task}") if (p / "checkpoints" / "last.ckpt").is_file())
    return runs[-1] if runs else None


def corpus_of(module) -> Path | None:  # noqa: ANN001
    """The release folder or zip a checkpoint was trained on, when it is on this machine."""
    config = module.hparams.data_state.get("data_config", {})
    if config.get("source") == "synthetic":
        from m2l_l2m.data.synthetic.release import default_release_dir

        path = default_release_dir(config["preset"], int(config["seed"]), config.get("data_root", "outputs/data"))
    elif config.get("path"):
        path = Path(config["path"])
    else:
        return None
    return path if path.exists() else None


def cmd_demo(args: argparse.Namespace) -> int:
    from m2l_l2m.demo.app import require_gradio

    require_gradio()  # before the models load: a missing extra is a one-line message
    os.environ.setdefault("GRADIO_ANALYTICS_ENABLED", "False")  # nothing leaves the machine
    from m2l_l2m.checkpoints import load_module, resolve_checkpoint_path
    from m2l_l2m.demo.app import build_app
    from m2l_l2m.demo.service import MAX_UPLOAD_BYTES, DemoService

    m2l_path = args.m2l or newest_make_train_run("m2l")
    l2m_path = args.l2m or newest_make_train_run("l2m")
    if m2l_path is None and l2m_path is None:
        raise ValueError("no checkpoints: pass --m2l and/or --l2m (checkpoints or run folders), or run `make train` "
                         f"first (it writes them under {MAKE_TRAIN_ROOT}/)")  # fmt: skip
    started = time.perf_counter()
    m2l = load_module(resolve_checkpoint_path(m2l_path), "m2l") if m2l_path else None
    l2m = load_module(resolve_checkpoint_path(l2m_path), "l2m") if l2m_path else None
    for name, module in (("m2l", m2l), ("l2m", l2m)):
        if module is None:
            warn(f"no {name} checkpoint: its tab is disabled")
    corpus = corpus_of(m2l) if m2l is not None else None
    service = DemoService(l2m, m2l, workdir=args.workdir, corpus=corpus, render_workers=min(2, os.cpu_count() or 1))
    app = build_app(service)
    print(f"models loaded in {time.perf_counter() - started:.1f} s (m2l: {m2l_path}, l2m: {l2m_path}; "
          f"corpus: {corpus or 'not on this machine'})")  # fmt: skip
    if args.host not in ("127.0.0.1", "localhost"):
        warn(f"listening on {args.host}: anyone who can reach this machine can use the page")
    try:
        app.queue(default_concurrency_limit=1).launch(
            server_name=args.host, server_port=args.port, max_file_size=MAX_UPLOAD_BYTES, share=False,
            allowed_paths=[str(service.workdir)], inbrowser=False,
        )  # fmt: skip
    finally:
        service.close()
    return 0


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Add ``demo`` to the ``m2l`` parser."""
    demo = commands.add_parser(
        "demo",
        help="the interactive page: type a sentence and watch the motions; drop a motion file and read "
        "its descriptions (needs the demo extra: pip install 'm2l_l2m[demo]')",
    )
    demo.add_argument("--m2l", default=None, help="motion-to-language checkpoint or run folder "
                      "(default: the newest make-train run's)")  # fmt: skip
    demo.add_argument("--l2m", default=None, help="language-to-motion checkpoint or run folder "
                      "(default: the newest make-train run's)")  # fmt: skip
    demo.add_argument("--host", default="127.0.0.1", help="address to listen on; 127.0.0.1 (the default) is this "
                      "machine only, 0.0.0.0 every network interface: only when you mean it")  # fmt: skip
    demo.add_argument("--port", type=int, default=7860)
    demo.add_argument("--workdir", default=None, help="where generated files go (default: a temporary folder)")
    demo.set_defaults(func=cmd_demo)
