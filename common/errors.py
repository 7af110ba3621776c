"""Typed errors. The CLI turns every `DockassistError` into one line on stderr and exit status 2."""

from __future__ import annotations


class DockassistError(Exception):
    """Base of every error a user can cause and fix. The message says what is wrong and how to fix it."""

    exit_code = 2


class ConfigError(DockassistError):
    """A config or scene file is missing, malformed or holds a bad value. Message: `file: field: problem`."""

    def __init__(self, source: str, field: str, problem: str):
        self.source, self.field, self.problem = source, field, problem
        where = f"{source}: {field}" if field else source
        super().__init__(f"{where}: {problem}")


class InputError(DockassistError):
    """Unusable input data (a point cloud, a joystick script, a command-line value)."""
