"""MASV: the reduced modal state-space model of a multi-actuator thrust vector control system.

Orr et al., "Advanced Modeling of Control-Structure Interaction in Thrust Vector Control Systems"
(SLS Core Stage TVC).  This package reads modal data; it never reads meshes.
"""
from .params import ActuatorParams, RigidLoad, actuator_preset, rs25_reference, total_stiffness
from .validation import ValidationError
from .modal_data import EngineModal, ModalData, load_modal_data, save_modal_data

__all__ = [
    "ActuatorParams", "RigidLoad", "actuator_preset", "rs25_reference", "total_stiffness",
    "ValidationError", "EngineModal", "ModalData", "load_modal_data", "save_modal_data",
]
