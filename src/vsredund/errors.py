"""One error hierarchy, so the CLI can turn every expected failure into a clear message and exit code."""


class VsredundError(Exception):
    """Base of every error vsredund raises on purpose."""


class ScenarioError(VsredundError, ValueError):
    """A scenario file is malformed: the message names the file, the key and what is expected."""


class ModelError(VsredundError):
    """A robot or scene model cannot be loaded or is inconsistent."""


class UnreachableError(VsredundError):
    """Inverse kinematics could not place the camera at the requested pose."""


class ServoStop(VsredundError):
    """The run must stop now; ``reason`` says why (it goes into the metrics' events). Raised by plants and
    feature sources (target lost, a joint limit about to be crossed, ...); the servo loop catches it."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class PartError(VsredundError):
    """A part of the loop (a feature task, a secondary task, a controller: often a user's plug-in) raised or
    returned values of the wrong shape; the message names the part and the shapes. The loop stops the run on
    it with that reason (the part's own exception, if any, is the ``__cause__``)."""
