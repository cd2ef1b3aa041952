"""Plants: what the controller drives. ``ideal`` (kinematic, this package) needs only numpy."""

from .base import Failure, Plant, RunFailure

__all__ = ["Failure", "Plant", "RunFailure"]
