"""Stopping a command with Ctrl-C: at once, cleanly, and taking back what it had begun to write.

A command runs in a worker thread while the main thread waits on it in short slices, so that
SIGINT (delivered to the main thread) is handled within a fraction of a second even while the
worker is inside a compiled JAX call that Python cannot interrupt. On SIGINT the main thread
removes the command's temporary and finished files (`drilljax.io.files.Outputs.discard`),
keeping those under the folders the command names (a sweep's finished chunks), prints one line
and ends the process with exit code 130 without waiting for the worker.
"""

from __future__ import annotations

import contextvars
import os
import sys
import threading
from collections.abc import Callable
from pathlib import Path

from drilljax.io.files import recording

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports a process ended by Ctrl-C
POLL_S = 0.1  # how often the main thread looks up from waiting


class _Outcome:
    def __init__(self):
        self.value = None
        self.error: BaseException | None = None


def _bar_shown() -> bool:
    """Whether a tqdm progress bar is open (its line on stderr is not finished)."""
    tqdm = sys.modules.get("tqdm")
    return bool(tqdm is not None and getattr(tqdm.tqdm, "_instances", None))


def _say_last(text: str) -> None:
    """Write `text` to stderr as the process's last output: whatever the worker prints from now
    on (a progress bar's next update included) goes to the null device."""
    err = os.dup(2)
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    os.dup2(null, 2)
    for stream in (sys.stdout, sys.stderr):  # what is still buffered goes to the null device too
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os.write(err, text.encode())


def run_interruptibly(fn: Callable[[], object], keep: Callable[[], list[Path]] = lambda: [],
                      kept_message: Callable[[list[Path]], str] | None = None):
    """``fn()`` in a worker thread; its result, or the exception it raised. On Ctrl-C: discard its
    outputs except under ``keep()``, print ``drilljax: interrupted; ...`` and exit 130."""
    outcome = _Outcome()
    with recording() as outputs:
        context = contextvars.copy_context()  # the worker writes into the same `Outputs`

        def work():
            try:
                outcome.value = context.run(fn)
            except BaseException as e:  # noqa: BLE001 (re-raised in the main thread)
                outcome.error = e

        worker = threading.Thread(target=work, name="drilljax-command", daemon=True)
        try:
            worker.start()
            while worker.is_alive():
                worker.join(POLL_S)
        except KeyboardInterrupt:
            kept = outputs.discard(keep=keep())
            if kept and kept_message is not None:
                line = kept_message(kept)
            elif kept:
                line = f"kept {len(kept)} finished files"
            else:
                line = "nothing written"
            _say_last(("\n" if _bar_shown() else "") + f"drilljax: interrupted; {line}\n")
            os._exit(EXIT_INTERRUPTED)  # the worker may be inside a compiled call: do not wait for it
    if outcome.error is not None:
        raise outcome.error
    return outcome.value
