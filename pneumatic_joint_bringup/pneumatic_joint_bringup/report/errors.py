"""The error of a report that cannot be made."""


class ReportError(RuntimeError):
    """The report cannot be made (missing or unreadable input, nothing to report)."""

