"""``datlan``: the project's commands as one console script (``[project.scripts]`` in pyproject.toml).

    datlan repro [--profile NAME] [--workers N] [dvc repro arguments]   # python -m stages.repro (make repro)
    datlan inspect PATH [--head N] [--png OUT]                         # python -m datlan.inspect
    datlan report [Hydra overrides]                                    # python -m stages.report

Each command hands its arguments unchanged to the entry point it names, so ``datlan X --help``
is that entry point's help. Installed with the package (``pip install -e .``, as ``make venv``
does).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

__all__ = ["COMMANDS", "main"]

#: Subcommand -> (module, what it runs). The module's ``main`` is called with the remaining arguments.
COMMANDS = {
    "repro": ("stages.repro", "the whole pipeline: dvc repro on a profile, then a summary (make repro)"),
    "inspect": ("datlan.inspect", "summarise an artifact file or folder"),
    "report": ("stages.report", "rebuild reports/ from the metrics (a Hydra app: takes overrides)"),
}

#: Commands whose ``main`` is a Hydra app: it reads its arguments from ``sys.argv``.
HYDRA_APPS = ("report",)


def _usage() -> str:
    lines = ["usage: datlan COMMAND [ARGUMENTS]", "", "commands:"]
    lines += [f"  {name:<8} {what} (python -m {module})" for name, (module, what) in COMMANDS.items()]
    lines += ["", "`datlan COMMAND --help` shows a command's own options."]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``datlan COMMAND ARGS``; returns the command's exit status (2 for an unknown command)."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print(_usage(), file=sys.stdout if args else sys.stderr)
        return 0 if args else 2
    name, rest = args[0], args[1:]
    if name not in COMMANDS:
        print(f"datlan: unknown command {name!r}; choose one of {', '.join(COMMANDS)} (datlan --help)",
              file=sys.stderr)
        return 2
    module = importlib.import_module(COMMANDS[name][0])
    if name in HYDRA_APPS:
        saved = sys.argv
        sys.argv = [f"datlan {name}", *rest]
        try:
            module.main()
        finally:
            sys.argv = saved
        return 0
    if name == "repro":
        from stages._common import INTERRUPTED

        try:
            return module.main(rest)
        except KeyboardInterrupt:
            print(INTERRUPTED, file=sys.stderr)
            return 130
    return module.main(rest)


if __name__ == "__main__":
    sys.exit(main())
