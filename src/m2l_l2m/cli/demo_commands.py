"""``m2l demo``: the interactive page (Gradio) over a language-to-motion and a motion-to-language checkpoint."""

from __future__ import annotations

import argparse
import atexit
import contextlib
import json
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import NoReturn

from m2l_l2m.cli.console import warn
from m2l_l2m.errors import UsageError

MAKE_TRAIN_ROOT = Path("outputs/make_train")
DESCRIBER_TASKS = ("m2l_root", "m2l")  # the best first: the root-block describer names kinds and directions best
GENERATOR_TASKS = ("l2m_tokens", "l2m")


def newest_make_train_run(task: str, root: Path = MAKE_TRAIN_ROOT) -> Path | None:
    """The newest ``make train`` run folder of ``task`` (m2l or l2m) that has a last checkpoint."""
    runs = sorted(p for p in root.glob(f"*/{task}") if (p / "checkpoints" / "last.ckpt").is_file())
    return runs[-1] if runs else None


def measured_judge(run: str | Path) -> float | None:
    """The share of rank-1 motions that the independent judge recognises in a language-to-motion
    run's ``eval/results.json`` (the test split where there is one); None where not measured."""
    path = Path(run)
    path = path.parent.parent if path.suffix == ".ckpt" else path  # <run>/checkpoints/x.ckpt
    results = path / "eval" / "results.json"
    try:
        fidelity = json.loads(results.read_text()).get("kind_fidelity") or {}
    except (OSError, ValueError):
        return None
    split = fidelity.get("test") or next(iter(fidelity.values()), None)
    return float(split["rank1"]) if isinstance(split, dict) and "rank1" in split else None


def default_runs(tasks: tuple[str, ...], root: Path = MAKE_TRAIN_ROOT) -> list[Path]:
    """The newest ``make train`` run of each of ``tasks`` that has one, in the order of ``tasks``."""
    return [run for run in (newest_make_train_run(task, root) for task in tasks) if run is not None]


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


def _load_generators(paths: list[Path]) -> dict[str, object]:
    """The language-to-motion modules by the page's name for them, the best by the measured judge first."""
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.demo.service import generator_label
    from m2l_l2m.lit.loading import load_module

    loaded = [(measured_judge(p), generator_label(m, p), m)
              for p in paths for m in [load_module(resolve_checkpoint_path(p), "l2m")]]  # fmt: skip
    loaded.sort(key=lambda item: -item[0] if item[0] is not None else 1.0)  # unmeasured last, in order
    for judge, name, _ in loaded:
        print(f"generator {name}: the judge recognises "
              + (f"{judge:.1%} of its rank-1 motions" if judge is not None else "(not measured)"))  # fmt: skip
    return {name: module for _, name, module in loaded}


def cmd_demo(args: argparse.Namespace) -> int:
    from m2l_l2m.demo.app import require_gradio

    require_gradio()  # before the models load: a missing extra is a one-line message
    os.environ.setdefault("GRADIO_ANALYTICS_ENABLED", "False")  # nothing leaves the machine
    from m2l_l2m.checkpoints import resolve_checkpoint_path
    from m2l_l2m.demo.app import build_app
    from m2l_l2m.demo.queue import Admission
    from m2l_l2m.demo.service import MAX_UPLOAD_BYTES, DemoService
    from m2l_l2m.lit.loading import load_module

    describer_paths = [Path(args.m2l)] if args.m2l else default_runs(DESCRIBER_TASKS)
    generator_paths = [Path(p) for p in args.l2m] if args.l2m else default_runs(GENERATOR_TASKS)
    if not describer_paths and not generator_paths:
        raise UsageError("no checkpoints: pass --m2l and/or --l2m (checkpoints or run folders), or run `make train` "
                         f"first (it writes them under {MAKE_TRAIN_ROOT}/)")  # fmt: skip
    admission = Admission(args.concurrency, args.max_wait)  # bad values refused before the models load
    started = time.perf_counter()
    describers = [load_module(resolve_checkpoint_path(p), "m2l") for p in describer_paths]
    generators = _load_generators(generator_paths)
    for name, present in (("m2l", describers), ("l2m", generators)):
        if not present:
            warn(f"no {name} checkpoint: its tab is disabled")
    m2l = describers[0] if describers else None
    corpus = corpus_of(m2l) if m2l is not None else None
    workers = min(2, os.cpu_count() or 1)
    with _stop_signals() as stop:  # from here on a stop signal ends the page cleanly, even while it starts
        service = DemoService(generators, m2l, workdir=args.workdir, corpus=corpus, render_workers=workers,
                              roundtrip_describers=describers[1:], max_workdir_mb=args.max_workdir_mb,
                              keep_minutes=args.keep_minutes)  # fmt: skip
        try:
            app = build_app(service, admission, cache_minutes=args.keep_minutes)
            print(f"models loaded in {time.perf_counter() - started:.1f} s (describer: "
                  f"{describer_paths[0] if describer_paths else None}; corpus: {corpus or 'not on this machine'}); "
                  f"answers in {service.workdir}, at most {args.max_workdir_mb:g} MB and {args.keep_minutes:g} min; "
                  f"{args.concurrency} at a time, {args.max_wait:g} s of waiting at most")  # fmt: skip
            if args.host not in ("127.0.0.1", "localhost"):
                warn(f"listening on {args.host}: anyone who can reach this machine can use the page")
            app.queue(default_concurrency_limit=None).launch(
                server_name=args.host, server_port=args.port, max_file_size=MAX_UPLOAD_BYTES, share=False,
                allowed_paths=[str(service.workdir)], inbrowser=False, prevent_thread_lock=True,
            )  # fmt: skip
            try:
                while not stop.wait(0.2):
                    pass
            finally:
                app.close()
        finally:
            service.close()
    print("the page stopped", flush=True)
    _exit_now()


def _exit_now() -> NoReturn:
    """End the process at once, exit handlers run: the page and its workers are closed, and the
    interpreter's teardown of torch and Gradio would take seconds more (2-4 s measured on 2 cores)
    that a stopping page should not."""
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


@contextlib.contextmanager
def _stop_signals() -> Iterator[threading.Event]:
    """An event set by SIGTERM, SIGINT (Ctrl-C) or SIGHUP while inside; the previous handlers after."""
    stop = threading.Event()
    signals = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in signals}
    try:
        yield stop
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Add ``demo`` to the ``m2l`` parser."""
    demo = commands.add_parser(
        "demo",
        help="the interactive page: type a sentence and watch the motions; drop a motion file and read "
        "its descriptions (needs the demo extra: pip install 'm2l_l2m[demo]')",
    )
    demo.add_argument("--m2l", default=None, help="motion-to-language checkpoint or run folder (default: the "
                      "newest make-train run's root-block describer, else its paper-feature one)")  # fmt: skip
    demo.add_argument("--l2m", nargs="+", default=None, metavar="RUN", help="language-to-motion checkpoints or run "
                      "folders, the page offers a choice when there are several (default: the newest make-train "
                      "run's token and mixture-density models, the one the judge recognises best first)")  # fmt: skip
    demo.add_argument("--host", default="127.0.0.1", help="address to listen on; 127.0.0.1 (the default) is this "
                      "machine only, 0.0.0.0 every network interface: only when you mean it")  # fmt: skip
    demo.add_argument("--port", type=int, default=7860)
    demo.add_argument("--workdir", default=None, help="where answers' files go (default: a temporary folder)")
    demo.add_argument("--max-workdir-mb", type=float, default=300.0, metavar="MB", help="the answers' files "
                      "together stay below this; the oldest go first (default: 300)")  # fmt: skip
    demo.add_argument("--keep-minutes", type=float, default=60.0, metavar="M", help="answers' files older "
                      "than this are removed, uploads too (default: 60)")  # fmt: skip
    demo.add_argument("--concurrency", type=int, default=1, help="answers computed at once; the others wait "
                      "in line, told their place (default: 1, right for 2 cores)")  # fmt: skip
    demo.add_argument("--max-wait", type=float, default=120.0, metavar="S", help="a visitor who would wait "
                      "longer gets a message to come back instead (default: 120 s)")  # fmt: skip
    demo.set_defaults(func=cmd_demo)
