"""One exception tree for the whole package.

Library code raises these; the CLI turns :class:`InputError` into one line and exit status 2.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

__all__ = [
    "BackendMissing",
    "ConfigError",
    "DomainError",
    "InputError",
    "PlanError",
    "PluginError",
    "PluginLoadError",
    "PluginNotFound",
    "TampChairsError",
]


class TampChairsError(Exception):
    """Base of every error raised by tamp_chairs."""


class InputError(TampChairsError):
    """Bad input from a user: a file, a key, a value.  The CLI exits 2 on it.

    Args:
        message: what is wrong.
        file: the file it comes from, if any.
        key: the key path inside the file (``tables[2].pose``), if any.
        line: the 1-based line in the file, where the parser knows it.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        key: str | None = None,
        line: int | None = None,
    ) -> None:
        self.message = message
        self.file = None if file is None else str(file)
        self.key = key
        self.line = line
        super().__init__(self.one_line())

    def one_line(self) -> str:
        """The error as ``file:line: key: message`` (parts that are unknown are left out)."""
        where = ""
        if self.file is not None:
            where = self.file + (f":{self.line}" if self.line is not None else "")
        elif self.line is not None:
            where = f"line {self.line}"
        parts = [p for p in (where, self.key) if p]
        return ": ".join([*parts, self.message])


class DomainError(InputError):
    """A domain file (or a Domain built in code) that is not a valid room."""


class ConfigError(InputError):
    """A planner, robot or experiment configuration that is not valid."""


class PluginError(TampChairsError):
    """A plugin that cannot be registered (wrong base class, duplicate name...)."""


class PluginLoadError(InputError):
    """A plugin that cannot be loaded: a ``--plugin`` file or module that is missing, does not
    import, or registers an invalid plugin, or an entry point that registers one.

    ``file`` names the plugin (its file, module or entry point); ``line`` is where it failed,
    when known.  The CLI exits 2 on it.
    """


class PluginNotFound(InputError, KeyError):
    """An unknown plugin name; the message lists the known ones."""

    def __init__(self, role: str, name: str, known: Sequence[str]) -> None:
        self.role = role
        self.name = name
        self.known = tuple(known)
        listed = ", ".join(sorted(self.known)) or "none"
        super().__init__(f"unknown {role} {name!r}; known: {listed}")

    def __str__(self) -> str:  # KeyError would quote the message
        return self.one_line()


class BackendMissing(TampChairsError):
    """An optional backend (sapien, ompl, meshcat, ray) that is not installed."""

    def __init__(self, backend: str, purpose: str) -> None:
        self.backend = backend
        super().__init__(
            f"{backend} is needed for {purpose}; install it with `pip install {backend}`"
        )


class PlanError(InputError):
    """A plan file that cannot be read or does not match its schema.  The CLI exits 2 on it."""
