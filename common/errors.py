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


class CloudFileError(InputError):
    """A point-cloud file whose header or data is not what the format says, or that would not fit the
    memory a depth frame may take. Message: `file: field: problem` (field: a header key such as
    POINTS, or DATA for the payload)."""

    def __init__(self, source: str, field: str, problem: str):
        self.source, self.field, self.problem = source, field, problem
        super().__init__(f"{source}: {field}: {problem}" if field else f"{source}: {problem}")
