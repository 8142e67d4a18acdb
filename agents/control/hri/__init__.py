"""The collaborative mode's control laws (Sutthi et al.) and the HRI loop's pure controller."""

from .controller import HRIController, HRIStep, at_mechanical_stop, rotation_law, translation_law
from .laws import (
    PI,
    NoRotation,
    OrientationHold,
    P,
    RotationLaw,
    SwitchedPI,
    TranslationLaw,
    ZRotation,
)
from .tare import Tare

__all__ = [
    "PI",
    "HRIController",
    "HRIStep",
    "NoRotation",
    "OrientationHold",
    "P",
    "RotationLaw",
    "SwitchedPI",
    "Tare",
    "TranslationLaw",
    "ZRotation",
    "at_mechanical_stop",
    "rotation_law",
    "translation_law",
]
