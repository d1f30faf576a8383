"""Exception types of pmp_schema; every one names the value that was wrong."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class PmpError(Exception):
    """Base class of every error raised by pmp_schema."""


class UnknownNameError(PmpError, KeyError):
    """A name that is not known; the message names the closest known ones.

    Attributes:
        name: the unknown name.
        closest: up to three known names that look like it.
    """

    kind = "name"

    def __init__(self, name: object, known: Iterable[object]) -> None:
        # names of the wrong type (numbers, lists) still get a message, not difflib's TypeError
        self.name = name if isinstance(name, str) else repr(name)
        self.closest = difflib.get_close_matches(self.name, [str(k) for k in known], n=3, cutoff=0.3)
        hint = f"; closest: {', '.join(self.closest)}" if self.closest else ""
        super().__init__(f"unknown {self.kind} {self.name!r}{hint}")

    def __str__(self) -> str:  # KeyError would quote the message again
        return str(self.args[0])


class UnknownFrameError(UnknownNameError):
    """A frame (effector, link) name that the body does not have."""

    kind = "frame"


class UnknownJointError(UnknownNameError):
    """A joint or joint-group name that the body does not have."""

    kind = "joint or group"


class UnknownRobotError(UnknownNameError):
    """A robot name that example-robot-data does not ship."""

    kind = "robot"


class UnknownObjectError(UnknownNameError):
    """An object name that the world, the working memory or a map does not know."""

    kind = "object"


class UnknownEffectorError(UnknownNameError):
    """An effector name that the world (or another client of effector names) does not have."""

    kind = "effector"


class InvalidTargetError(PmpError, ValueError):
    """A goal (target point, path, orientation) that is not finite or has the wrong shape."""


class InvalidConfigurationError(PmpError, ValueError):
    """A joint configuration of the wrong size, not finite, or outside the joint limits."""


class InvalidParameterError(PmpError, ValueError):
    """A parameter (duration, stiffness, radius, ...) outside its documented range."""


class InvalidTypeError(InvalidParameterError, TypeError):
    """An argument of the wrong type (a string where a list of names goes, a number where a field goes)."""


class LimitExceededError(InvalidParameterError):
    """A size (samples, duration, physics steps) beyond the limit that keeps memory and time bounded."""


class UndrivenEffectorError(PmpError, ValueError):
    """An effector frame that no moving joint of the body drives: no goal could ever move it."""


class RobotLoadError(PmpError):
    """A URDF or its meshes could not be found or parsed."""


class MissingExtraError(PmpError, ImportError):
    """An optional extra that a feature needs is not installed; the message names the install command.

    Attributes:
        extra: the extra's name in ``pyproject.toml`` (e.g. "cluster").
        command: the command that installs it.
    """

    def __init__(self, feature: str, *, extra: str, module: str) -> None:
        self.extra = extra
        self.command = f"pip install 'pmp_schema[{extra}]'"
        super().__init__(f"{feature} needs {module}, from the optional extra {extra!r}: {self.command} "
                         f"(in a checkout: pip install '.[{extra}]')", name=module)


class ServerConnectionError(PmpError, ConnectionError):
    """A server (a meshcat viewer's, a Ray head) that does not answer at the address given in time."""


class ClusterConnectionError(ServerConnectionError):
    """A cluster (e.g. a Ray head) that cannot be reached at the address given."""


class MissingPathError(PmpError, FileNotFoundError):
    """A file to read, or the directory to write into, that does not exist."""


class CorruptStateError(PmpError):
    """A saved learnt state that is truncated, corrupt or of an unknown format."""


class BrowserError(PmpError):
    """A headless browser (Chromium) that is missing, fails or times out while rendering a page."""


class NoExperienceError(PmpError, LookupError):
    """An object that a learnt network has no experience of (e.g. never pushed, nor anything like it)."""
