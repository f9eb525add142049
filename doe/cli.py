"""The ``doe`` command line: parse arguments, call the library, print.

Each subcommand lives in :mod:`doe.commands` as a module with ``add_parser``
(registers its arguments) and ``run(args) -> int``. Everything a command does is
reachable from Python; tests drive the CLI in-process through :func:`main`.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
import warnings

from doe.errors import loaded_user_errors

#: subcommand name -> module under doe.commands; imported lazily so that
#: ``doe --help`` and light commands do not pay for MuJoCo or statsmodels.
COMMANDS: dict[str, str] = {
    "simulate": "simulate",
    "design": "design",
    "run": "run",
    "fit": "fit",
    "limit": "invert",
    "window": "invert",
    "optimum": "invert",
    "report": "report",
    "workspace": "workspace",
    "init": "init",
    "augment": "augment",
}


#: what argparse reads as a negative number rather than an option: -1, -1.5, -.5, -1e6, -2.5E-3
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="doe",
        description="Design of experiments and response surfaces for HOBM-LWR systems.",
    )
    from doe import __version__

    parser.add_argument("--version", action="version", version=f"hobm-doe {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, module in COMMANDS.items():
        try:
            mod = importlib.import_module(f"doe.commands.{module}")
        except ModuleNotFoundError as exc:  # a command not built yet
            if exc.name != f"doe.commands.{module}":
                raise
            continue
        mod.add_parser(sub, name)
    for p in (parser, *sub.choices.values()):
        # argparse takes "-1e6" for an option (its test knows only -1 and -1.5): numbers in every form
        p._negative_number_matcher = NEGATIVE_NUMBER
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``doe`` command line; return the exit code.

    Any of :data:`doe.errors.USER_ERRORS` (a user mistake, from any layer) is printed as one line
    ``doe <command>: error: <message>`` on stderr and gives exit code 2, with
    no traceback.
    """
    from doe.cli_values import negative_values

    # no command renders: without this, importing MuJoCo loads its GLFW context (glfw, cffi and a
    # C parser) for nothing; a MUJOCO_GL the user set is kept
    os.environ.setdefault("MUJOCO_GL", "disable")
    # one BLAS thread, set before NumPy loads (doe.execution.one_blas_thread says why); a count the
    # user set is kept here, and a campaign still runs its own arithmetic on one thread
    from doe.execution import BLAS_THREAD_VARIABLES

    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
    parser = _build_parser()
    args = parser.parse_args(negative_values(list(sys.argv[1:] if argv is None else argv)))
    try:
        from doe.execution import figure_workers

        figure_workers()  # a malformed HOBM_DOE_FIGURE_WORKERS is one line before anything runs
        with warnings.catch_warnings():
            # a warning is for the user: one plain line, never our source file and line of code
            warnings.showwarning = _plain_warning
            return int(args.func(args) or 0)
    except loaded_user_errors() as exc:  # evaluated only when something was raised
        msg = " ".join(str(exc).split("\n"))
        print(f"doe {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `doe design study.toml | head`: not an error of ours
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except OSError as exc:  # a file or folder that cannot be read or written
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"doe {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"doe {args.command}: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        # the sizes we know of are refused before they are built; this is what is left
        print(f"doe {args.command}: error: out of memory; ask for fewer runs, points or rows "
              "(nothing was stored for the work in progress)", file=sys.stderr)
        return 2


#: numpy's floating-point warnings: a value they are about is refused, or said, by the check that follows
_FLOAT_WARNINGS = re.compile(r"^(overflow|invalid value|divide by zero|underflow) encountered in ")


def _plain_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """``warning: <message>`` on one line of stderr (the message names the file and key)."""
    text = " ".join(str(message).split())
    if issubclass(category, RuntimeWarning) and _FLOAT_WARNINGS.match(text):
        return
    print(f"warning: {text}", file=file if file is not None else sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
