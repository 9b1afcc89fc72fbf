"""User-facing errors.

Every error a user can cause (a bad override, a missing file, a planner that found nothing) is a
`LeaperError`: the CLI prints its message as one line on stderr and exits non-zero, with no
traceback. Anything else escaping is a bug and keeps its traceback.
"""


class LeaperError(Exception):
    """An error with a one-line message that names the problem and, where there is one, the fix."""

    exit_code = 2


class ConfigError(LeaperError):
    """A config value that is out of range, of the wrong type, or unknown."""


class InvalidStateError(LeaperError):
    """A C-state that overlaps the wall or another body, or leaves the table."""


class PlanningFailed(LeaperError):
    """The planner found no solution within its time limit."""

    exit_code = 3


class ArtifactError(LeaperError):
    """A missing, corrupt or mismatched file (plan, checkpoint, run folder)."""
