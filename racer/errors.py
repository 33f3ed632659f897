"""Errors a user can cause. The CLI prints them on one line and exits with status 2."""


class RacerError(Exception):
    """A fault in the user's input: the message names the file, the key and what is allowed."""


class TrackError(RacerError):
    """A track file or track definition that is not a valid closed road."""


class ConfigError(RacerError):
    """A setting with an unknown key or a value out of range."""


class ActionError(RacerError):
    """Actions that are NaN or infinite, or of the wrong shape."""
