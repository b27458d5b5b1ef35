"""The `drilljax` command line: parse and check everything (without JAX), then run the command
(`drilljax.cli.commands`) in a worker thread that Ctrl-C stops at once (`drilljax.cli.interrupt`).

Exit codes: 0 done, 1 a solve failed or stdout was closed, 2 bad input (one line naming the
option or key), 130 interrupted."""

from __future__ import annotations

import os
import sys

from drilljax.cli.checks import Job, check
from drilljax.cli.interrupt import run_interruptibly
from drilljax.cli.parser import UsageError, build_parser
from drilljax.errors import CaseError, SimulationError
from drilljax.io.grid import checkpoint_dir


def _run(job: Job) -> None:
    from drilljax.cli.commands import COMMANDS  # the commands module loads JAX only as it runs

    command = job.args.command
    if command == "case":  # instant: no worker, nothing to interrupt
        COMMANDS[command](job)
        return
    if command == "sweep":
        folder = checkpoint_dir(job.args.out)
        chunks = lambda kept: [p for p in kept if p.name.startswith("chunk_")]  # noqa: E731

        def keep():  # the finished chunks, if there are any: a rerun resumes from them
            return [folder] if any(folder.glob("chunk_*.npz")) else []

        def kept_message(kept):
            n = len(chunks(kept))
            return (f"kept {n} finished chunk{'s' if n != 1 else ''} in {folder}; "
                    "rerun the same command to resume")

        run_interruptibly(lambda: COMMANDS[command](job), keep, kept_message)
    else:
        run_interruptibly(lambda: COMMANDS[command](job))


def main(argv=None) -> int:
    try:
        args = build_parser().parse_args(argv)
        _run(check(args))
        sys.stdout.flush()  # a closed pipe shows here, not in the flush at exit
    except (CaseError, UsageError) as e:
        print(f"drilljax: error: {e}", file=sys.stderr)
        return 2
    except SimulationError as e:
        print(f"drilljax: simulation failed: {e}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # the reader of stdout stopped early (e.g. `| head`): no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # so that the exit flush is quiet
        return 1
    except KeyboardInterrupt:  # during the checks, before any work
        print("drilljax: interrupted; nothing written", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
