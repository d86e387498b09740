"""Typed errors of the numerical core.

Every error carries a human-readable reason; the API maps them to HTTP 422.
"""


class ResetLabError(ValueError):
    """Base class of every domain error raised by :mod:`resetlab.core`."""

    #: dotted name of the offending input, when known (e.g. ``"freq_hz"``)
    field: str | None = None

    def __init__(self, message: str, field: str | None = None):
        super().__init__(message)
        if field is not None:
            self.field = field


class InvalidSystemError(ResetLabError):
    """A block, transfer function or state space that cannot be used (improper, non-finite, bad shape)."""


class InvalidFrequencyError(ResetLabError):
    """A frequency that is non-positive or non-finite."""

    field = "freq_hz"


class UnstableModeError(ResetLabError):
    """The controller has a mode with positive real part: the describing function is undefined."""


class SingularResetError(ResetLabError):
    """Delta_R (paper eq. 2) is singular at some frequency."""

    def __init__(self, message: str, freq_hz: float):
        super().__init__(message, field="freq_hz")
        self.freq_hz = float(freq_hz)


class PlantError(ResetLabError):
    """A plant that cannot be used for the requested computation (e.g. an FRF in a time simulation)."""

    field = "plant"
