"""Version, git commit and run metadata recorded in every output (house style item 9)."""

from __future__ import annotations

import platform
import sys

# version, commit and the numeric stack's versions come from the one implementation the
# distribution has (mdrflash's public provenance module)
from mdrflash.provenance import git_commit, package_version, stack_versions

__all__ = ["package_version", "git_commit", "provenance"]


def provenance(parameters: dict | None = None, command: list[str] | None = None) -> dict:
    """Provenance block for JSON outputs and figures.

    Parameters
    ----------
    parameters : dict, optional
        Parameters of the run.
    command : list of str, optional
        Command line; default ``sys.argv``.

    Returns
    -------
    dict
        ``version``, ``git_commit``, ``command``, ``python``, ``versions`` (the numeric
        stack), ``parameters``.
    """
    return {
        "version": package_version(),
        "git_commit": git_commit(),
        "command": list(sys.argv if command is None else command),
        "python": platform.python_version(),
        "versions": dict(stack_versions()),
        "parameters": dict(parameters or {}),
    }
