"""Running the package's console scripts fast in tests: forked from a process that imported them once.

Starting ``m2l-train`` imports torch, Lightning and Hydra, about 7-9 s on the 2-core machine, which
was most of the suite's time. Here a multiprocessing fork server imports the entry points once; each
call forks a fresh process from it that runs one command as its console script would (argv, its own
environment and working folder, stdout and stderr to files, threads joined and atexit handlers run at the
end, as the interpreter does) and
exits with the command's code. The server does no torch work before it forks, so no thread pool is
copied into the children. ``M2L_TEST_FORK=0`` runs every command as a plain subprocess instead;
``tests/cli/test_cli_main.py::test_console_script_is_installed`` always does.
"""

from __future__ import annotations

import atexit
import importlib
import multiprocessing
import os
import subprocess
import sys
import tempfile
import threading
import traceback
from pathlib import Path

ENTRY_POINTS = {
    "m2l": "m2l_l2m.cli.main:main",
    "m2l-train": "m2l_l2m.cli.train:main",
    "m2l-eval": "m2l_l2m.cli.evaluate:main",
}  # fmt: skip (pyproject's [project.scripts])
# not wandb: it makes a media folder when imported, which the first child's exit would delete for all
_PRELOAD = ["m2l_l2m.cli.train", "m2l_l2m.cli.evaluate", "m2l_l2m.evaluation.m2l", "m2l_l2m.evaluation.l2m",
            "m2l_l2m.cli.main", "m2l_l2m.lit.l2m_module",
            "m2l_l2m.lit.m2l_module"]  # fmt: skip
_context = None


def enabled() -> bool:
    return os.environ.get("M2L_TEST_FORK", "1") != "0"


def _fork_context():  # noqa: ANN202
    global _context
    if _context is None:
        _context = multiprocessing.get_context("forkserver")
        _context.set_forkserver_preload(_PRELOAD)
    return _context


def _run_entry_point(tool: str, args: list[str], env: dict[str, str], cwd: str, out: str, err: str) -> None:
    """The forked child: one console-script run; never returns (exits with the command's code)."""
    os.environ.clear()
    os.environ.update(env)
    os.chdir(cwd)
    for fd, path in ((1, out), (2, err)):
        os.dup2(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC), fd)
    sys.argv = [tool, *args]
    module, function = ENTRY_POINTS[tool].split(":")
    code = 0
    try:
        result = getattr(importlib.import_module(module), function)()
        code = result if isinstance(result, int) else 0
    except SystemExit as exit_:
        if exit_.code is None or isinstance(exit_.code, int):
            code = exit_.code or 0
        else:
            print(exit_.code, file=sys.stderr)
            code = 1
    except BaseException:  # noqa: BLE001 - as the interpreter would: traceback on stderr, code 1
        traceback.print_exc()
        code = 1
    try:
        # what the interpreter does at exit, in its order (multiprocessing children skip it): join
        # the non-daemon threads and run their exit hooks (loky stops its workers there), then atexit
        threading._shutdown()
        atexit._run_exitfuncs()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def run_forked(tool: str, args: list[str], env: dict[str, str]) -> subprocess.CompletedProcess:
    """Run ``tool args`` like ``subprocess.run(capture_output=True, text=True)`` would."""
    run = ForkedRun(tool, list(args), env)
    out, err = run.communicate()
    return subprocess.CompletedProcess([tool, *args], run.returncode, out, err)


class ForkedRun:
    """A console-script run started in the background (the ``subprocess.Popen`` calls tests make:
    ``pid``, ``poll``, ``send_signal``, ``communicate``, ``returncode``)."""

    def __init__(self, tool: str, args: list[str], env: dict[str, str]) -> None:
        if tool not in ENTRY_POINTS:
            raise ValueError(f"unknown console script {tool!r}")
        self._folder = tempfile.TemporaryDirectory(prefix="m2l-fork-")
        self._out, self._err = Path(self._folder.name, "stdout"), Path(self._folder.name, "stderr")
        self._process = _fork_context().Process(target=_run_entry_point, args=(
            tool, list(args), dict(env), os.getcwd(), str(self._out), str(self._err)))  # fmt: skip
        self._process.start()
        self.pid = self._process.pid

    @property
    def returncode(self) -> int | None:
        return self._process.exitcode

    def poll(self) -> int | None:
        return self._process.exitcode

    def send_signal(self, sig: int) -> None:
        if self._process.exitcode is None:
            os.kill(self.pid, sig)

    def communicate(self) -> tuple[str, str]:
        """Wait for the end: (stdout, stderr)."""
        self._process.join()
        out, err = self._out.read_text(errors="replace"), self._err.read_text(errors="replace")
        self._folder.cleanup()
        return out, err
