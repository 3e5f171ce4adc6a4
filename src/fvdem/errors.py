"""Exception hierarchy of fvdem, and the exit status of each kind of failure.

A library never calls ``sys.exit``; the command line (:func:`fvdem.tools.cli.main`) turns
an :class:`FvdemError` into one line per problem and the class's ``exit_status``
(docs/architecture.md rule 4; the table is in docs/reliability.md):

====  =====================================================================
0     finished
1     internal error (a bug in fvdem; ``--debug`` shows the traceback)
2     bad input: :class:`CaseError` (case file, ``--set``, particles file, a case
      too large for this machine, a resume refused because the physics changed,
      a plain run refused on a case with the outputs of an earlier run:
      :class:`OutputsExistError`)
3     output or operating-system failure: :class:`OutputError` (disk full,
      read-only or unwritable directory), :class:`CheckpointError` (no readable
      checkpoint), out of memory
4     numerical failure: :class:`StabilityError`, :class:`ConvergenceError`
5     the case directory is in use by another run: :class:`LockError`
128+n stopped by signal n after writing a checkpoint: 130 SIGINT (Ctrl-C),
      143 SIGTERM (batch schedulers), 138 SIGUSR1 (:class:`Interrupted`)
141   the reader of the output went away (``fvdem check CASE | head``)
====  =====================================================================
"""

from __future__ import annotations

import errno as _errno
import os
import signal as _signal

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_INPUT = 2
EXIT_OUTPUT = 3
EXIT_NUMERICAL = 4
EXIT_BUSY = 5


class FvdemError(Exception):
    """Base class of every error fvdem raises on purpose."""

    exit_status = EXIT_INTERNAL


class CaseError(FvdemError):
    """A case directory or one of its values is invalid.

    Parameters
    ----------
    problems : list of str
        One human-readable line per problem; each names the file, the key,
        the allowed values and their unit.
    """

    exit_status = EXIT_INPUT

    def __init__(self, problems):
        if isinstance(problems, str):
            problems = [problems]
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class OutputsExistError(CaseError):
    """A fresh run was asked for on a case that holds the outputs of an earlier run.

    Nothing was deleted; the message names ``--resume`` and ``--overwrite``
    (``Simulation(case, resume=True)`` / ``overwrite=True`` in Python).
    """


class FvdemWarning(UserWarning):
    """Something a run recovered from and the user should know (a skipped checkpoint,
    a rebuilt ``.pvd`` index, a stale lock taken over); also written to ``log.fvdem``."""


class StabilityError(FvdemError):
    """A run became unstable (NaN, a grain left the domain, excessive overlap)."""

    exit_status = EXIT_NUMERICAL


class ConvergenceError(FvdemError):
    """An iterative gas solve did not converge (time, residual, suggestion)."""

    exit_status = EXIT_NUMERICAL


class OutputError(FvdemError):
    """A file could not be written or read for an operating-system reason.

    Parameters
    ----------
    path : str or Path
        The file (or directory) concerned.
    reason : str
        What went wrong and what to do, one line.
    errno : int or None
        The ``errno`` of the underlying :class:`OSError`.
    """

    exit_status = EXIT_OUTPUT

    def __init__(self, path, reason, errno=None):
        self.path = str(path)
        self.reason = reason
        self.errno = errno
        super().__init__(f"{self.path}: {reason}")


class CheckpointError(FvdemError):
    """A checkpoint file is unreadable: truncated, corrupt, not a checkpoint, old format.

    Parameters
    ----------
    path : str or Path
        The checkpoint file.
    reason : str
        What is wrong with it (one line).
    """

    exit_status = EXIT_OUTPUT

    def __init__(self, path, reason):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class LockError(FvdemError):
    """Another live run holds the lock on the case directory."""

    exit_status = EXIT_BUSY


class Interrupted(FvdemError):
    """A run stopped on a signal after writing a checkpoint.

    Parameters
    ----------
    message : str
        What happened and the command that continues the run.
    signum : int
        The signal (``signal.SIGINT``, ``SIGTERM``, ``SIGUSR1``); the exit status
        is ``128 + signum`` as for a process killed by it.
    """

    def __init__(self, message, signum=_signal.SIGINT):
        self.signum = int(signum)
        super().__init__(message)

    @property
    def exit_status(self) -> int:
        return 128 + self.signum


_NO_SPACE = {_errno.ENOSPC, getattr(_errno, "EDQUOT", _errno.ENOSPC)}
_NOT_WRITABLE = {_errno.EACCES, _errno.EPERM, _errno.EROFS}


#: the continuation named by :func:`output_error` when the caller gives none
RESUME_HINT = "fvdem run CASE --resume"


def output_error(exc: OSError, path=None, action: str = "write",
                 resume: str | None = None) -> OutputError:
    """An :class:`OutputError` naming the file and what to do, from an :class:`OSError`.

    Parameters
    ----------
    exc : OSError
        The failure (``errno``, ``strerror``, ``filename`` are used).
    path : str or Path, optional
        The file meant (default: ``exc.filename``).
    action : str
        ``"write"``, ``"read"``, ``"create"``: the verb of the message.
    resume : str, optional
        The shell command that continues the run (default :data:`RESUME_HINT`, which the
        run replaces by its own); ``""`` for a command that is not a run.
    """
    known = path if path is not None else exc.filename
    path = str(known) if known is not None else "(a file fvdem writes)"
    code = exc.errno
    what = exc.strerror or str(exc) or type(exc).__name__
    name = _errno.errorcode.get(code, "") if code is not None else ""
    tag = f"{what} ({name})" if name else what
    folder = os.path.dirname(os.path.abspath(path)) if known is not None else "the case directory"
    # resume="" (a command that is not a run): "run the command again"
    then = "then run the command again" if resume == "" else \
        f"then continue with `{resume or RESUME_HINT}`"
    if code in _NO_SPACE:
        hint = (f"free space on the disk holding {folder} (or move the case to a larger "
                f"disk), {then}")
    elif code in _NOT_WRITABLE:
        hint = (f"make {folder} writable ({then}), or copy the case "
                "somewhere writable with `fvdem new NEW --from CASE` and use that")
    elif code == _errno.ENOENT:
        hint = f"check that {folder} exists"
    elif code in (_errno.EEXIST, _errno.ENOTDIR):  # `VTK` a file, say
        hint = (f"{path} (or a folder above it) is a file where fvdem needs a folder: move "
                f"it aside, {then}")
    elif code == _errno.EISDIR:  # `log.fvdem` a folder, say
        hint = f"{path} is a folder where fvdem writes a file: move it aside, {then}"
    else:
        hint = "check the disk and the file's permissions"
    return OutputError(path, f"cannot {action}: {tag}; {hint}", code)


def with_resume(err: OutputError, command: str, note: str = "") -> OutputError:
    """``err`` with :data:`RESUME_HINT` replaced by the run's own ``command`` (and ``note``
    appended), for the errors of the writers, which do not know the command."""
    reason = err.reason.replace(f"`{RESUME_HINT}`", f"`{command}`") + note
    out = OutputError(err.path, reason, err.errno)
    out.__cause__ = err.__cause__
    return out
