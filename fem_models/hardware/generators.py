"""The structure generators a hardware description may name, with their parameters (m) and defaults.

The meshing code lives in :mod:`fem_models.structures`; the names and parameters live here so
that a misspelt generator or parameter is rejected when the hardware is loaded (not when meshing),
without the description importing the mesher.
"""
from __future__ import annotations

#: ``cantilever_box``: the clamped solid beam of the V3 yardstick.
CANTILEVER_BOX_DEFAULTS = dict(length=2.0, width=0.1, height=0.14)

#: ``single_engine``: thrust post + one cantilever arm and pad per actuator (netgen ``grading``).
SINGLE_ENGINE_DEFAULTS = dict(post_half=0.15, post_top=1.0, arm_width=0.14, arm_depth=0.135,
                              pad_size=0.12, pad_thickness=0.06, grading=0.3)

#: ``core_stage``: four engine mounts under two thrust beams and an upper ring.
CORE_STAGE_DEFAULTS = dict(post_half=0.15, post_top=1.2, arm_width=0.14, arm_depth=0.152, pad_size=0.12,
                           pad_thickness=0.06, beam_width=0.35, beam_depth=0.6, ring_inner=2.45,
                           ring_width=0.22, ring_height=0.45, ring_overlap=0.25, grading=0.5)

#: Generator name -> its parameters and their defaults.
GENERATOR_PARAMETERS = {
    "cantilever_box": CANTILEVER_BOX_DEFAULTS,
    "single_engine": SINGLE_ENGINE_DEFAULTS,
    "core_stage": CORE_STAGE_DEFAULTS,
}
