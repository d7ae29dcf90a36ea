"""Result frames: the bearing's state encoded in the DBC's ``BearingStatus`` message."""

from __future__ import annotations

import math

__all__ = ["RESULT_MESSAGE", "result_message", "status_frame"]

RESULT_MESSAGE = "BearingStatus"


def result_message(db):
    """The DBC message results are published in (``BearingStatus``), or a MappingError."""
    from ..errors import MappingError

    try:
        return db.get_message_by_name(RESULT_MESSAGE)
    except KeyError:
        raise MappingError(f"publishing results needs message {RESULT_MESSAGE!r} (LambdaMax, Stable, "
                           "Frequency, VibrationRms) in the DBC") from None


def status_frame(message, timestamp: float, lambda_max: float, stable: bool, frequency: float,
                 vibration_rms: float):
    """A ``can.Message`` of ``message`` (``BearingStatus``) at ``timestamp`` [s].

    Parameters
    ----------
    lambda_max : float
        [1/s] (signal ``LambdaMax``).
    stable : bool
        (``Stable``).
    frequency : float
        Of the least-stable mode [Hz] (``Frequency``).
    vibration_rms : float
        RMS journal velocity [m/s]; sent in mm/s (``VibrationRms``).

    Each value is clipped to what its signal can carry (its DBC minimum and maximum, else its raw
    range), so an extreme λ_max saturates the signal instead of failing to encode.
    """
    import can

    values = {"LambdaMax": lambda_max, "Stable": int(bool(stable)), "Frequency": frequency,
              "VibrationRms": vibration_rms * 1e3}
    values = {k: _clip(message.get_signal_by_name(k), v) for k, v in values.items()}
    return can.Message(arbitration_id=message.frame_id, data=message.encode(values), is_extended_id=False,
                       timestamp=timestamp)


def _clip(signal, value: float) -> float:
    """``value`` within the signal's DBC minimum/maximum, and within what its raw bits can carry."""
    lo = signal.minimum if signal.minimum is not None else -math.inf
    hi = signal.maximum if signal.maximum is not None else math.inf
    if signal.minimum is None or signal.maximum is None:
        bits = signal.length
        raw_lo, raw_hi = (-(2 ** (bits - 1)), 2 ** (bits - 1) - 1) if signal.is_signed else (0, 2**bits - 1)
        lo = max(lo, raw_lo * signal.scale + signal.offset)
        hi = min(hi, raw_hi * signal.scale + signal.offset)
    return min(max(value, lo), hi)
