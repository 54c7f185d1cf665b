"""Bad input is refused up front: one row per class of bad input, over every field class
of the case TOML, the config files themselves and every command-line option of every command.

Each row must exit 2 within seconds, print a message naming the field, write nothing (no report
directory created, no file in the working directory) and leave an existing report untouched.
The rows run in-process through ``verification.cli.main``; a few run through a real subprocess
(the installed entry point's behaviour: exit status and no traceback).

``LOAD_TIME_ROWS`` are the rows refused by the hardware/params readers themselves (strict types,
file encodings, array-size bounds, geometric feasibility at load).
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from verification import cli

from tests.toml_text import DELETE, dumps, embedded_case_doc, mutate

ROOT = Path(__file__).resolve().parents[1]
BASES = {"F": embedded_case_doc("single-engine"), "S": embedded_case_doc("rs25-simplex")}
AN, QK, HW = ("analysis",), ("quick",), ("hardware",)
ST, MAT, PAR = HW + ("structure",), HW + ("structure", "material"), HW + ("structure", "params")
E0, A0, A1 = HW + ("engines", 0), HW + ("actuators", 0), HW + ("actuators", 1)
NOZ, OV = E0 + ("nozzle",), A0 + ("overrides",)
LOAD, SACT = ("simplex", "load"), ("simplex", "actuator")
GOOD_MP = {"mass": 3412.0, "cg": [0.0, 0.0, -1.5], "inertia_cg": [[3000.0, 0, 0], [0, 3000.0, 0], [0, 0, 2000.0]]}
VERIFY = ["verify", "--config", "{cfg}", "--out", "{out}"]


def cfg(rid, base, muts, expect, argv=VERIFY, quick=False):
    """A row on a mutated copy of an embedded case: ``muts`` is a list of (path, new value)."""
    return pytest.param(base, muts, None, list(argv) + (["--quick"] if quick else []), expect, id=rid)


def raw(rid, data: bytes, expect, argv=VERIFY):
    """A row on a config file with exactly these bytes."""
    return pytest.param(None, None, data, list(argv), expect, id=rid)


def opt(rid, argv, expect):
    """A row of command-line options only (the embedded cases)."""
    return pytest.param(None, None, None, list(argv), expect, id=rid)


def mp(path=E0, **change):
    """Replace the engine's nozzle by mass properties (with changes)."""
    return [(path + ("nozzle",), DELETE), (path + ("mass_properties",), dict(GOOD_MP, **change))]


ROWS = [
    # -- the case table ------------------------------------------------------------------------
    cfg("case-name-int", "F", [(("name",), 5)], "name"),
    cfg("case-name-missing", "F", [(("name",), DELETE)], "name"),
    cfg("case-name-empty", "S", [(("name",), "")], "name"),
    cfg("case-kind-missing", "F", [(("kind",), DELETE)], "kind"),
    cfg("case-kind-unknown", "F", [(("kind",), "plate")], "kind"),
    cfg("case-kind-int", "S", [(("kind",), 1)], "kind"),
    cfg("case-description-int", "F", [(("description",), 3)], "description"),
    cfg("case-unknown-key", "F", [(("bogus",), 1)], "bogus"),
    cfg("case-fem-without-hardware", "F", [(HW, DELETE)], "hardware"),
    cfg("case-analysis-not-table", "F", [(AN, 5)], "[analysis]"),
    cfg("case-quick-not-table", "F", [(QK, "fast")], "[quick]", quick=True),
    # -- [analysis]: types ---------------------------------------------------------------------
    cfg("an-fem_modes-float", "F", [(AN + ("fem_modes",), 40.0)], "[analysis].fem_modes"),
    cfg("an-fem_modes-str", "F", [(AN + ("fem_modes",), "40")], "[analysis].fem_modes"),
    cfg("an-fem_modes-bool", "F", [(AN + ("fem_modes",), True)], "[analysis].fem_modes"),
    cfg("an-fem_modes-zero", "F", [(AN + ("fem_modes",), 0)], "[analysis].fem_modes"),
    cfg("an-fem_modes-negative", "F", [(AN + ("fem_modes",), -1)], "[analysis].fem_modes"),
    cfg("an-fem_modes-huge", "F", [(AN + ("fem_modes",), 10**6)], "[analysis].fem_modes"),
    cfg("an-fem_modes-above-dofs", "F", [(AN + ("fem_modes",), 1500)], "[analysis].fem_modes"),
    cfg("an-cb_modes-negative", "F", [(AN + ("cb_modes",), -1)], "[analysis].cb_modes"),
    cfg("an-cb_modes-float", "F", [(AN + ("cb_modes",), 1.5)], "[analysis].cb_modes"),
    cfg("an-cb_modes-str", "F", [(AN + ("cb_modes",), "x")], "[analysis].cb_modes"),
    cfg("an-cb_modes-bool", "F", [(AN + ("cb_modes",), False)], "[analysis].cb_modes"),
    cfg("an-cb_modes-above-dofs", "F", [(AN + ("cb_modes",), 1900)], "[analysis].cb_modes"),
    cfg("an-n_freq-zero", "F", [(AN + ("n_freq",), 0)], "[analysis].n_freq"),
    cfg("an-n_freq-one", "F", [(AN + ("n_freq",), 1)], "[analysis].n_freq"),
    cfg("an-n_freq-float", "F", [(AN + ("n_freq",), 2.5)], "[analysis].n_freq"),
    cfg("an-n_freq-str", "F", [(AN + ("n_freq",), "200")], "[analysis].n_freq"),
    cfg("an-n_freq-huge", "F", [(AN + ("n_freq",), 10**8)], "[analysis].n_freq"),
    cfg("an-cutoff-zero", "F", [(AN + ("cutoff_hz",), 0.0)], "[analysis].cutoff_hz"),
    cfg("an-cutoff-negative", "F", [(AN + ("cutoff_hz",), -100.0)], "[analysis].cutoff_hz"),
    cfg("an-cutoff-nan", "F", [(AN + ("cutoff_hz",), float("nan"))], "[analysis].cutoff_hz"),
    cfg("an-cutoff-inf", "F", [(AN + ("cutoff_hz",), float("inf"))], "[analysis].cutoff_hz"),
    cfg("an-cutoff-str", "F", [(AN + ("cutoff_hz",), "100")], "[analysis].cutoff_hz"),
    cfg("an-cutoff-bool", "F", [(AN + ("cutoff_hz",), True)], "[analysis].cutoff_hz"),
    cfg("an-cutoff-below-band", "F", [(AN + ("cutoff_hz",), 10.0)], "[analysis].cutoff_hz"),
    cfg("an-eig_max-zero", "F", [(AN + ("eig_max_hz",), 0.0)], "[analysis].eig_max_hz"),
    cfg("an-eig_max-nan", "F", [(AN + ("eig_max_hz",), float("nan"))], "[analysis].eig_max_hz"),
    cfg("an-eig_max-inf", "F", [(AN + ("eig_max_hz",), float("inf"))], "[analysis].eig_max_hz"),
    cfg("an-eig_max-str", "F", [(AN + ("eig_max_hz",), "40")], "[analysis].eig_max_hz"),
    cfg("an-eig_max-above-cutoff", "F", [(AN + ("eig_max_hz",), 500.0)], "[analysis].eig_max_hz"),
    cfg("an-step_amplitude-zero", "F", [(AN + ("step_amplitude",), 0.0)], "[analysis].step_amplitude"),
    cfg("an-step_amplitude-negative", "F", [(AN + ("step_amplitude",), -1e-4)], "[analysis].step_amplitude"),
    cfg("an-step_amplitude-nan", "F", [(AN + ("step_amplitude",), float("nan"))], "[analysis].step_amplitude"),
    cfg("an-step_amplitude-str", "F", [(AN + ("step_amplitude",), "1e-4")], "[analysis].step_amplitude"),
    cfg("an-step_duration-zero", "F", [(AN + ("step_duration",), 0.0)], "[analysis].step_duration"),
    cfg("an-step_duration-inf", "F", [(AN + ("step_duration",), float("inf"))], "[analysis].step_duration"),
    cfg("an-step_duration-str", "F", [(AN + ("step_duration",), "0.4")], "[analysis].step_duration"),
    cfg("an-step_h-zero", "F", [(AN + ("step_h",), 0.0)], "[analysis].step_h"),
    cfg("an-step_h-nan", "F", [(AN + ("step_h",), float("nan"))], "[analysis].step_h"),
    cfg("an-step_h-inf", "F", [(AN + ("step_h",), float("inf"))], "[analysis].step_h"),
    cfg("an-step_h-bool", "F", [(AN + ("step_h",), True)], "[analysis].step_h"),
    cfg("an-step_h-above-duration", "F", [(AN + ("step_h",), 1.0)], "[analysis].step_h"),
    cfg("an-step_h-tiny", "F", [(AN + ("step_h",), 1e-9)], "[analysis].step_h"),
    cfg("an-zeta-negative", "F", [(AN + ("damping",), {"zeta": -0.1})], "[analysis].damping.zeta"),
    cfg("an-zeta-one", "F", [(AN + ("damping",), {"zeta": 1.0})], "[analysis].damping.zeta"),
    cfg("an-zeta-two", "F", [(AN + ("damping",), {"zeta": 2})], "[analysis].damping.zeta"),
    cfg("an-zeta-nan", "F", [(AN + ("damping",), {"zeta": float("nan")})], "[analysis].damping.zeta"),
    cfg("an-zeta-inf", "F", [(AN + ("damping",), {"zeta": float("inf")})], "[analysis].damping.zeta"),
    cfg("an-zeta-str", "F", [(AN + ("damping",), {"zeta": "0.01"})], "[analysis].damping.zeta"),
    cfg("an-zeta-bool", "F", [(AN + ("damping",), {"zeta": True})], "[analysis].damping.zeta"),
    cfg("an-zeta-old-key", "F", [(AN + ("zeta",), 0.01)], "[analysis]: unknown keys ['zeta']"),
    cfg("an-damping-not-table", "F", [(AN + ("damping",), 0.005)], "[analysis].damping"),
    cfg("an-damping-model", "F", [(AN + ("damping",), {"model": "rayleigh"})], "[analysis].damping.model"),
    cfg("an-damping-unknown-key", "F", [(AN + ("damping",), {"alpha": 1.0})], "[analysis].damping.alpha"),
    cfg("an-damping-f_ref-zero", "F", [(AN + ("damping",), {"f_ref_hz": 0.0})], "[analysis].damping.f_ref_hz"),
    cfg("an-damping-f_ref-word", "F", [(AN + ("damping",), {"f_ref_hz": "pendulum"})], "[analysis].damping.f_ref_hz"),
    cfg("an-damping-f_ref-bool", "F", [(AN + ("damping",), {"f_ref_hz": True})], "[analysis].damping.f_ref_hz"),
    cfg("an-residual-str-no", "F", [(AN + ("residual",), "no")], "[analysis].residual"),
    cfg("an-residual-str-yes", "F", [(AN + ("residual",), "yes")], "[analysis].residual"),
    cfg("an-residual-int", "F", [(AN + ("residual",), 0)], "[analysis].residual"),
    cfg("an-static_modes-unknown", "F", [(AN + ("static_modes",), "RBE1")], "[analysis].static_modes"),
    cfg("an-static_modes-int", "F", [(AN + ("static_modes",), 2)], "[analysis].static_modes"),
    cfg("an-condensation-unknown", "F", [(AN + ("condensation",), "Loaded")], "[analysis].condensation"),
    cfg("an-condensation-bool", "F", [(AN + ("condensation",), True)], "[analysis].condensation"),
    cfg("an-damped_static-str", "F", [(AN + ("damped_static_modes",), "no")], "[analysis].damped_static_modes"),
    cfg("an-damped_static-int", "F", [(AN + ("damped_static_modes",), 1)], "[analysis].damped_static_modes"),
    cfg("an-band-reversed", "F", [(AN + ("band_hz",), [30.0, 0.5])], "[analysis].band_hz"),
    cfg("an-band-zero", "F", [(AN + ("band_hz",), [0.0, 30.0])], "[analysis].band_hz"),
    cfg("an-band-one-value", "F", [(AN + ("band_hz",), [0.5])], "[analysis].band_hz"),
    cfg("an-band-inf", "F", [(AN + ("band_hz",), [0.5, float("inf")])], "[analysis].band_hz"),
    cfg("an-band-nan", "F", [(AN + ("band_hz",), [float("nan"), 30.0])], "[analysis].band_hz"),
    cfg("an-band-str", "F", [(AN + ("band_hz",), "0.5-30")], "[analysis].band_hz"),
    cfg("an-band-str-entry", "F", [(AN + ("band_hz",), [0.5, "30"])], "[analysis].band_hz"),
    cfg("an-band-bool-entry", "F", [(AN + ("band_hz",), [True, 30.0])], "[analysis].band_hz"),
    cfg("an-cutoffs-decreasing", "F", [(AN + ("cutoffs_hz",), [100.0, 50.0])], "[analysis].cutoffs_hz"),
    cfg("an-cutoffs-one", "F", [(AN + ("cutoffs_hz",), [100.0])], "[analysis].cutoffs_hz"),
    cfg("an-cutoffs-nan", "F", [(AN + ("cutoffs_hz",), [float("nan"), 100.0])], "[analysis].cutoffs_hz"),
    cfg("an-cutoffs-inf", "F", [(AN + ("cutoffs_hz",), [60.0, float("inf")])], "[analysis].cutoffs_hz"),
    cfg("an-cutoffs-zero", "F", [(AN + ("cutoffs_hz",), [0.0, 100.0])], "[analysis].cutoffs_hz"),
    cfg("an-cutoffs-repeated", "F", [(AN + ("cutoffs_hz",), [60.0, 60.0])], "[analysis].cutoffs_hz"),
    cfg("an-cutoffs-str", "F", [(AN + ("cutoffs_hz",), "60")], "[analysis].cutoffs_hz"),
    cfg("an-cutoffs-str-entry", "F", [(AN + ("cutoffs_hz",), [60.0, "100"])], "[analysis].cutoffs_hz"),
    cfg("an-maxh-zero", "F", [(AN + ("maxh",), 0.0)], "[analysis].maxh"),
    cfg("an-maxh-negative", "F", [(AN + ("maxh",), -0.1)], "[analysis].maxh"),
    cfg("an-maxh-nan", "F", [(AN + ("maxh",), float("nan"))], "[analysis].maxh"),
    cfg("an-maxh-inf", "F", [(AN + ("maxh",), float("inf"))], "[analysis].maxh"),
    cfg("an-maxh-str", "F", [(AN + ("maxh",), "0.1")], "[analysis].maxh"),
    cfg("an-maxh-bool", "F", [(AN + ("maxh",), True)], "[analysis].maxh"),
    cfg("an-maxh-tiny", "F", [(AN + ("maxh",), 1e-4)], "[analysis].maxh"),
    cfg("an-maxh-small", "F", [(AN + ("maxh",), 0.015)], "[analysis].maxh"),
    cfg("an-step_actuator-unknown", "F", [(AN + ("step_actuator",), "E9-pitch")], "[analysis].step_actuator"),
    cfg("an-step_actuator-int", "F", [(AN + ("step_actuator",), 5)], "[analysis].step_actuator"),
    cfg("an-unknown-key", "F", [(AN + ("bogus",), 1)], "bogus"),
    cfg("an-simplex-unknown-key", "S", [(AN, {"bogus": 1})], "bogus"),
    cfg("an-simplex-cutoffs", "S", [(AN, {"cutoffs_hz": [100.0, 50.0]})], "[analysis].cutoffs_hz"),
    # -- [quick] -------------------------------------------------------------------------------
    cfg("qk-maxh-tiny", "F", [(QK + ("maxh",), 1e-3)], "[quick].maxh", quick=True),
    cfg("qk-maxh-str", "F", [(QK + ("maxh",), "0.2")], "[quick].maxh", quick=True),
    cfg("qk-step_h-above-duration", "F", [(QK + ("step_h",), 1.0)], "[quick].step_h", quick=True),
    cfg("qk-fem_modes-zero", "F", [(QK + ("fem_modes",), 0)], "[quick].fem_modes", quick=True),
    cfg("qk-fem_modes-above-dofs", "F", [(QK + ("fem_modes",), 900)], "[quick].fem_modes", quick=True),
    cfg("qk-zeta-big", "F", [(QK + ("damping",), {"zeta": 1.5})], "[quick].damping.zeta", quick=True),
    cfg("qk-residual-str", "F", [(QK + ("residual",), "no")], "[quick].residual", quick=True),
    cfg("qk-step_actuator-unknown", "F", [(QK + ("step_actuator",), "E9")], "[quick].step_actuator", quick=True),
    cfg("qk-cutoff-below-band", "F", [(QK + ("cutoff_hz",), 5.0)], "[quick].cutoff_hz", quick=True),
    cfg("qk-cutoffs-decreasing", "F", [(QK + ("cutoffs_hz",), [3.0, 2.0])], "[quick].cutoffs_hz", quick=True),
    cfg("qk-n_freq-one", "F", [(QK + ("n_freq",), 1)], "[quick].n_freq", quick=True),
    cfg("qk-unknown-key", "F", [(QK + ("bogus",), 1)], "bogus", quick=True),
    # -- hardware ------------------------------------------------------------------------------
    cfg("hw-name-missing", "F", [(HW + ("name",), DELETE)], "name"),
    cfg("hw-engines-missing", "F", [(HW + ("engines",), DELETE)], "engines"),
    cfg("hw-actuators-missing", "F", [(HW + ("actuators",), DELETE)], "actuators"),
    cfg("hw-engines-empty", "F", [(HW + ("engines",), [])], "engines"),
    cfg("hw-actuators-empty", "F", [(HW + ("actuators",), [])], "actuators"),
    cfg("hw-gravity-short", "F", [(HW + ("gravity",), [0.0, -9.8])], "gravity"),
    cfg("hw-gravity-str", "F", [(HW + ("gravity",), "down")], "gravity"),
    cfg("hw-gravity-nan", "F", [(HW + ("gravity",), [0.0, 0.0, float("nan")])], "gravity"),
    cfg("hw-unknown-key", "F", [(HW + ("bogus",), 1)], "bogus"),
    cfg("hw-structure-missing", "F", [(ST, DELETE)], "structure"),
    cfg("hw-structure-unknown-key", "F", [(ST + ("bogus",), 1)], "bogus"),
    cfg("st-generator-misspelt", "F", [(ST + ("generator",), "single_engin")], "hardware.structure"),
    cfg("st-generator-int", "F", [(ST + ("generator",), 5)], "generator"),
    cfg("st-generator-cantilever", "F", [(ST + ("generator",), "cantilever_box")], "hardware.structure"),
    cfg("st-maxh-zero", "F", [(ST + ("maxh",), 0.0)], "maxh"),
    cfg("st-maxh-nan", "F", [(ST + ("maxh",), float("nan"))], "maxh"),
    cfg("st-maxh-inf", "F", [(ST + ("maxh",), float("inf"))], "maxh"),
    cfg("st-maxh-tiny", "F", [(ST + ("maxh",), 1e-4)], "hardware.structure.maxh"),
    cfg("st-maxh-missing", "F", [(ST + ("maxh",), DELETE)], "maxh"),
    cfg("st-patch_model-unknown", "F", [(ST + ("patch_model",), "soft")], "patch_model"),
    cfg("st-params-misspelt", "F", [(PAR + ("arm_dpth",), 0.1)], "arm_dpth"),
    cfg("st-params-negative", "F", [(PAR + ("arm_depth",), -0.1)], "hardware.structure.params.arm_depth"),
    cfg("st-params-str", "F", [(PAR + ("arm_depth",), "0.1")], "hardware.structure.params.arm_depth"),
    cfg("st-params-nan", "F", [(PAR + ("post_half",), float("nan"))], "hardware.structure.params.post_half"),
    cfg("st-params-bool", "F", [(PAR + ("pad_size",), True)], "hardware.structure.params.pad_size"),
    cfg("st-params-grading", "F", [(PAR + ("grading",), 2.0)], "hardware.structure.params.grading"),
    cfg("st-params-not-table", "F", [(PAR, 5)], "params"),
    cfg("mat-E-zero", "F", [(MAT + ("E",), 0.0)], "material.E"),
    cfg("mat-E-negative", "F", [(MAT + ("E",), -2e11)], "material.E"),
    cfg("mat-E-nan", "F", [(MAT + ("E",), float("nan"))], "material.E"),
    cfg("mat-nu-half", "F", [(MAT + ("nu",), 0.5)], "material.nu"),
    cfg("mat-nu-minus-one", "F", [(MAT + ("nu",), -1.0)], "material.nu"),
    cfg("mat-rho-zero", "F", [(MAT + ("rho",), 0.0)], "material.rho"),
    cfg("mat-unknown-key", "F", [(MAT + ("G",), 8e10)], "G"),
    cfg("eng-name-missing", "F", [(E0 + ("name",), DELETE)], "name"),
    cfg("eng-gimbal-missing", "F", [(E0 + ("gimbal",), DELETE)], "gimbal"),
    cfg("eng-gimbal-short", "F", [(E0 + ("gimbal",), [0.0, 0.0])], "gimbal"),
    cfg("eng-gimbal-str", "F", [(E0 + ("gimbal",), "origin")], "gimbal"),
    cfg("eng-pitch-not-unit", "F", [(E0 + ("pitch_axis",), [0.0, 2.0, 0.0])], "pitch_axis"),
    cfg("eng-yaw-not-orthogonal", "F", [(E0 + ("yaw_axis",), [0.0, 1.0, 0.0])], "yaw_axis"),
    cfg("eng-thrust-negative", "F", [(E0 + ("thrust",), -1.0)], "thrust"),
    cfg("eng-thrust-nan", "F", [(E0 + ("thrust",), float("nan"))], "thrust"),
    cfg("eng-thrust_direction-not-unit", "F", [(E0 + ("thrust_direction",), [0.0, 0.0, 2.0])], "thrust_direction"),
    cfg("eng-nozzle-and-mass", "F", [(E0 + ("mass_properties",), GOOD_MP)], "mass_properties"),
    cfg("eng-neither-nozzle-nor-mass", "F", [(NOZ, DELETE)], "mass_properties"),
    cfg("eng-K_n-shape", "F", [(E0 + ("K_n",), [[1.0]])], "K_n"),
    cfg("eng-K_n-nan", "F", [(E0 + ("K_n",), [[float("nan"), 0, 0], [0, 0, 0], [0, 0, 0]])], "K_n"),
    cfg("eng-D_n-shape", "F", [(E0 + ("D_n",), [1.0, 2.0])], "D_n"),
    cfg("eng-unknown-key", "F", [(E0 + ("bogus",), 1)], "bogus"),
    cfg("eng-duplicate-names", "F", [(HW + ("engines", 1), BASES["F"]["hardware"]["engines"][0])], "engines"),
    cfg("eng-three-actuators", "F", [(HW + ("actuators", 2), dict(BASES["F"]["hardware"]["actuators"][0],
                                                                   name="E1-third"))], "at most two"),
    cfg("noz-shape-unknown", "F", [(NOZ + ("shape",), "spike")], "nozzle.shape"),
    cfg("noz-length-zero", "F", [(NOZ + ("length",), 0.0)], "nozzle.length"),
    cfg("noz-exit-below-throat", "F", [(NOZ + ("exit_radius",), 0.1)], "nozzle.exit_radius"),
    cfg("noz-sections-few", "F", [(NOZ + ("sections",), 8)], "nozzle.sections"),
    cfg("noz-sections-float", "F", [(NOZ + ("sections",), 512.5)], "nozzle.sections"),
    cfg("noz-exit-angle-above-initial", "F", [(NOZ + ("bell_exit_angle_deg",), 40.0)], "bell_exit_angle_deg"),
    cfg("noz-angle-90", "F", [(NOZ + ("bell_initial_angle_deg",), 95.0)], "bell_initial_angle_deg"),
    cfg("noz-wall-negative", "F", [(NOZ + ("wall_thickness",), -0.01)], "nozzle.wall_thickness"),
    cfg("noz-density-zero", "F", [(NOZ + ("density",), 0.0)], "nozzle.density"),
    cfg("noz-powerhead-negative", "F", [(NOZ + ("powerhead_mass",), -1.0)], "nozzle.powerhead_mass"),
    cfg("noz-unknown-key", "F", [(NOZ + ("bogus",), 1)], "bogus"),
    cfg("mp-mass-zero", "F", mp(mass=0.0), "mass_properties.mass"),
    cfg("mp-mass-negative", "F", mp(mass=-5.0), "mass_properties.mass"),
    cfg("mp-cg-short", "F", mp(cg=[0.0, -1.5]), "mass_properties.cg"),
    cfg("mp-inertia-unsymmetric", "F", mp(inertia_cg=[[3000.0, 10, 0], [0, 3000.0, 0], [0, 0, 2000.0]]),
        "mass_properties.inertia_cg"),
    cfg("mp-inertia-not-physical", "F", mp(inertia_cg=[[100.0, 0, 0], [0, 100.0, 0], [0, 0, 5000.0]]),
        "mass_properties.inertia_cg"),
    cfg("mp-inertia-negative", "F", mp(inertia_cg=[[-1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]), "mass_properties.inertia_cg"),
    cfg("mp-missing-inertia", "F", [(NOZ, DELETE), (E0 + ("mass_properties",), {"mass": 1.0, "cg": [0, 0, -1.0]})],
        "inertia_cg"),
    cfg("mp-unknown-key", "F", mp(bogus=1), "bogus"),
    cfg("act-name-missing", "F", [(A0 + ("name",), DELETE)], "name"),
    cfg("act-engine-unknown", "F", [(A0 + ("engine",), "E9")], "E9"),
    cfg("act-structure_point-missing", "F", [(A0 + ("structure_point",), DELETE)], "structure_point"),
    cfg("act-structure_point-short", "F", [(A0 + ("structure_point",), [0.75, 0.0])], "structure_point"),
    cfg("act-zero-length", "F", [(A0 + ("engine_point",), [0.75, 0.0, 0.45])], "zero-length"),
    cfg("act-preset-unknown", "F", [(A0 + ("preset",), "rs26")], "preset"),
    cfg("act-duplicate-names", "F", [(A1 + ("name",), "E1-pitch")], "actuators.name"),
    cfg("act-name-with-dot", "F", [(A0 + ("name",), "E1.pitch"), (AN + ("step_actuator",), "E1.pitch")], "E1.pitch"),
    cfg("act-unknown-key", "F", [(A0 + ("bogus",), 1)], "bogus"),
    cfg("ov-not-table", "F", [(OV, 5)], "overrides"),
    cfg("ov-unknown-field", "F", [(OV, {"K_ax": 1e8})], "K_ax"),
    cfg("ov-K_ac-zero", "F", [(OV, {"K_ac": 0.0})], "K_ac"),
    cfg("ov-K_ac-negative", "F", [(OV, {"K_ac": -1e8})], "K_ac"),
    cfg("ov-K_ac-nan", "F", [(OV, {"K_ac": float("nan")})], "K_ac"),
    cfg("ov-K_ac-bool", "F", [(OV, {"K_ac": True})], "K_ac"),
    cfg("ov-zeta_v-zero", "F", [(OV, {"zeta_v": 0.0})], "zeta_v"),
    cfg("ov-tau_d-zero", "F", [(OV, {"tau_d": 0.0})], "tau_d"),
    cfg("ov-A_p-negative", "F", [(OV, {"A_p": -8.6e-3})], "A_p"),
    cfg("ov-k_d-negative", "F", [(OV, {"k_d": -1.0})], "k_d"),
    cfg("ov-omega_v-inf", "F", [(OV, {"omega_v": float("inf")})], "omega_v"),
    # -- the simplex case ----------------------------------------------------------------------
    cfg("sx-J_n-negative", "S", [(LOAD + ("J_n",), -1.0)], "J_n"),
    cfg("sx-J_n-zero", "S", [(LOAD + ("J_n",), 0.0)], "J_n"),
    cfg("sx-K_L-zero", "S", [(LOAD + ("K_L",), 0.0)], "K_L"),
    cfg("sx-R-nan", "S", [(LOAD + ("R",), float("nan"))], "R"),
    cfg("sx-K_n-inf", "S", [(LOAD + ("K_n",), float("inf"))], "K_n"),
    cfg("sx-R-huge", "S", [(LOAD + ("R",), 1.3e154)], "simplex.load"),
    cfg("sx-K_n-destabilising", "S", [(LOAD + ("K_n",), -1e9)], "simplex.load"),
    cfg("sx-J_n-tiny", "S", [(LOAD + ("J_n",), 1e-300)], "simplex.load"),
    cfg("sx-command-R-huge", "S", [(LOAD + ("R",), 1e200)], "simplex.load", argv=["simplex", "--config", "{cfg}"]),
    cfg("sx-actuator-omega_v-huge", "S", [(SACT + ("omega_v",), 1e12)], "omega_v"),
    cfg("ov-omega_v-huge", "F", [(OV, {"omega_v": 1e12})], "hardware.actuators[E1-pitch]"),
    cfg("ov-tau_d-tiny", "F", [(OV, {"tau_d": 1e-300})], "hardware.actuators[E1-pitch]"),
    cfg("sx-load-unknown-key", "S", [(LOAD + ("K_X",), 1.0)], "K_X"),
    cfg("sx-load-not-table", "S", [(LOAD, 5)], "load"),
    cfg("sx-preset-unknown", "S", [(SACT + ("preset",), "rs26")], "preset"),
    cfg("sx-actuator-K_ac-zero", "S", [(SACT + ("K_ac",), 0.0)], "K_ac"),
    cfg("sx-actuator-missing-fields", "S", [(SACT, {"A_p": 8.6e-3})], "simplex.actuator"),
    cfg("sx-unknown-key", "S", [(("simplex", "bogus"), 1)], "bogus"),
    cfg("sx-command-J_n", "S", [(LOAD + ("J_n",), -1.0)], "J_n", argv=["simplex", "--config", "{cfg}"]),
    cfg("sx-command-unknown", "S", [(LOAD + ("K_X",), 1.0)], "K_X", argv=["simplex", "--config", "{cfg}"]),
    # -- the same bad case through every command that reads a case ------------------------------
    cfg("modes-bad-case", "F", [(AN + ("residual",), "no")], "[analysis].residual",
        argv=["modes", "--config", "{cfg}"]),
    cfg("frf-bad-case", "F", [(AN + ("maxh",), 1e-4)], "[analysis].maxh", argv=["frf", "--config", "{cfg}"]),
    cfg("margins-bad-case", "F", [(AN + ("fem_modes",), 0)], "[analysis].fem_modes",
        argv=["margins", "--config", "{cfg}"]),
    cfg("convergence-bad-case", "F", [(ST + ("generator",), "nope")], "hardware.structure.generator",
        argv=["convergence", "--config", "{cfg}"]),
    cfg("geometry-bad-case", "F", [(A0 + ("engine",), "E9")], "E9", argv=["geometry", "--config", "{cfg}"]),
    cfg("baseline-bad-case", "F", [(AN + ("step_h",), 1e-9)], "[analysis].step_h",
        argv=["baseline", "update", "--config", "{cfg}", "--into", "{out}"]),
    cfg("frf-input-unknown", "F", [], "--input", argv=["frf", "--config", "{cfg}", "--input", "E9-pitch"]),
    cfg("frf-output-unknown", "F", [], "--output", argv=["frf", "--config", "{cfg}", "--output", "x_a[E9]"]),
    # -- the config file itself ----------------------------------------------------------------
    raw("file-malformed-toml", b"name = 'x'\nkind = 'fem'\n[analysis\n", "malformed TOML"),
    raw("file-empty", b"", "name"),
    raw("file-duplicate-key", b"name = 'a'\nname = 'b'\nkind = 'simplex'\n", "malformed TOML"),
    raw("file-array-top", b"kind = 'simplex'\n[[name]]\nx = 1\n", "name"),
    opt("file-missing", ["verify", "--config", "{cfg}.does-not-exist", "--out", "{out}"], "cannot read"),
    opt("file-is-directory", ["verify", "--config", "{dir}", "--out", "{out}"], "is a directory"),
    opt("simplex-file-missing", ["simplex", "--config", "{cfg}.nope"], "cannot read"),
    raw("simplex-file-malformed", b"[load\n", "malformed TOML", argv=["simplex", "--config", "{cfg}"]),
    # -- command-line options ------------------------------------------------------------------
    opt("no-command", [], "command"),
    opt("unknown-command", ["frobnicate"], "frobnicate"),
    opt("verify-unknown-case", ["verify", "--case", "nope", "--out", "{out}"], "nope"),
    opt("verify-empty-case", ["verify", "--case", "", "--out", "{out}"], "unknown case"),
    opt("verify-case-and-config", ["verify", "--case", "rs25-simplex", "--config", "x.toml", "--out", "{out}"], "--config"),
    opt("verify-unknown-option", ["verify", "--bogus", "--out", "{out}"], "--bogus"),
    opt("verify-empty-out", ["verify", "--case", "rs25-simplex", "--out", ""], "--out"),
    opt("verify-empty-json", ["verify", "--case", "rs25-simplex", "--out", "{out}", "--json", ""], "--json"),
    opt("verify-baselines-missing", ["verify", "--case", "rs25-simplex", "--out", "{out}", "--baselines", "{dir}/nope"],
        "--baselines"),
    opt("verify-baselines-file", ["verify", "--case", "rs25-simplex", "--out", "{out}", "--baselines", "{cfg}"],
        "--baselines"),
    opt("verify-quick-value", ["verify", "--quick=3", "--out", "{out}"], "--quick"),
    opt("verify-case-missing-value", ["verify", "--case"], "--case"),
    opt("cases-unknown-option", ["cases", "--bogus"], "--bogus"),
    opt("cases-extra-argument", ["cases", "extra"], "extra"),
    opt("modes-two-cases", ["modes", "--case", "rs25-simplex", "--case", "single-engine"], "--case"),
    opt("modes-unknown-case", ["modes", "--case", "nope"], "nope"),
    opt("modes-zeta-negative", ["modes", "--case", "rs25-simplex", "--zeta", "-0.1"], "--zeta"),
    opt("modes-zeta-one", ["modes", "--case", "rs25-simplex", "--zeta", "1"], "--zeta"),
    opt("modes-zeta-nan", ["modes", "--case", "rs25-simplex", "--zeta", "nan"], "--zeta"),
    opt("modes-zeta-inf", ["modes", "--case", "rs25-simplex", "--zeta", "inf"], "--zeta"),
    opt("modes-zeta-word", ["modes", "--case", "rs25-simplex", "--zeta", "true"], "--zeta"),
    opt("modes-zeta-empty", ["modes", "--case", "rs25-simplex", "--zeta", ""], "--zeta"),
    opt("modes-unknown-option", ["modes", "--bogus"], "--bogus"),
    opt("frf-n-zero", ["frf", "--case", "rs25-simplex", "-n", "0"], "-n"),
    opt("frf-n-one", ["frf", "--case", "rs25-simplex", "-n", "1"], "-n"),
    opt("frf-n-negative", ["frf", "--case", "rs25-simplex", "-n", "-5"], "-n"),
    opt("frf-n-float-notation", ["frf", "--case", "rs25-simplex", "-n", "1e8"], "-n"),
    opt("frf-n-huge", ["frf", "--case", "rs25-simplex", "-n", "100000000"], "-n"),
    opt("frf-n-word", ["frf", "--case", "rs25-simplex", "-n", "many"], "-n"),
    opt("frf-f-min-zero", ["frf", "--case", "rs25-simplex", "--f-min", "0"], "--f-min"),
    opt("frf-f-min-negative", ["frf", "--case", "rs25-simplex", "--f-min", "-1"], "--f-min"),
    opt("frf-f-min-nan", ["frf", "--case", "rs25-simplex", "--f-min", "nan"], "--f-min"),
    opt("frf-f-min-inf", ["frf", "--case", "rs25-simplex", "--f-min", "inf"], "--f-min"),
    opt("frf-f-min-word", ["frf", "--case", "rs25-simplex", "--f-min", "low"], "--f-min"),
    opt("frf-f-max-nan", ["frf", "--case", "rs25-simplex", "--f-max", "nan"], "--f-max"),
    opt("frf-f-max-inf", ["frf", "--case", "rs25-simplex", "--f-max", "inf"], "--f-max"),
    opt("frf-f-min-above-f-max", ["frf", "--case", "rs25-simplex", "--f-min", "10", "--f-max", "1"], "--f-max"),
    opt("frf-f-min-equal-f-max", ["frf", "--case", "rs25-simplex", "--f-min", "5", "--f-max", "5"], "--f-max"),
    opt("frf-input-unknown-simplex", ["frf", "--case", "rs25-simplex", "--input", "B7"], "--input"),
    opt("frf-output-unknown-simplex", ["frf", "--case", "rs25-simplex", "--output", "x_a[B7]"], "--output"),
    opt("frf-zeta-big", ["frf", "--case", "rs25-simplex", "--zeta", "1.5"], "--zeta"),
    opt("frf-two-cases", ["frf", "--case", "rs25-simplex", "--case", "rs25-simplex"], "--case"),
    opt("margins-zeta-negative", ["margins", "--case", "rs25-simplex", "--zeta", "-1"], "--zeta"),
    opt("margins-zeta-nan", ["margins", "--case", "rs25-simplex", "--zeta", "nan"], "--zeta"),
    opt("margins-two-cases", ["margins", "--case", "rs25-simplex", "--case", "core-stage-ambient"], "--case"),
    opt("margins-unknown-case", ["margins", "--case", "nope"], "nope"),
    opt("geometry-simplex-case", ["geometry", "--case", "rs25-simplex"], "case"),
    opt("geometry-two-cases", ["geometry", "--case", "single-engine", "--case", "core-stage-ambient"], "--case"),
    opt("geometry-zeta-not-an-option", ["geometry", "--case", "single-engine", "--zeta", "0.1"], "--zeta"),
    opt("geometry-unknown-case", ["geometry", "--case", "nope"], "nope"),
    opt("convergence-simplex-case", ["convergence", "--case", "rs25-simplex"], "case"),
    opt("convergence-two-cases", ["convergence", "--case", "single-engine", "--case", "single-engine"], "--case"),
    opt("convergence-empty-out", ["convergence", "--case", "single-engine", "--out", ""], "--out"),
    opt("baseline-no-action", ["baseline"], "action"),
    opt("baseline-unknown-action", ["baseline", "erase"], "erase"),
    opt("baseline-unknown-case", ["baseline", "check", "--case", "nope"], "nope"),
    opt("baseline-into-file", ["baseline", "update", "--case", "rs25-simplex", "--into", "{cfg}"], "--into"),
    opt("baseline-config-missing", ["baseline", "check", "--config", "{cfg}.nope"], "cannot read"),
    opt("baseline-case-and-config", ["baseline", "check", "--case", "rs25-simplex", "--config", "x.toml"], "--config"),
    opt("simplex-quick-not-an-option", ["simplex", "--quick"], "--quick"),
    opt("simplex-unknown-option", ["simplex", "--bogus"], "--bogus"),
]

#: Rows refused when the hardware and parameter files are read: strict types in the hardware/params
#: parsers (no silent coercion of strings), file encodings, array-size bounds, geometric
#: feasibility at load.
LOAD_TIME_ROWS = [
    cfg("load-st-maxh-str", "F", [(ST + ("maxh",), "0.1")], "hardware.structure.maxh"),
    cfg("load-mat-E-str", "F", [(MAT + ("E",), "2e11")], "hardware.structure.material.E"),
    cfg("load-eng-thrust-str", "F", [(E0 + ("thrust",), "1e6")], "hardware.engines[E1].thrust"),
    cfg("load-mp-mass-str", "F", mp(mass="3412"), "mass_properties.mass"),
    cfg("load-ov-K_ac-str", "F", [(OV, {"K_ac": "1e8"})], "hardware.actuators[E1-pitch].overrides.K_ac"),
    cfg("load-sx-J_n-str", "S", [(LOAD + ("J_n",), "9000")], "simplex.load.J_n"),
    cfg("load-noz-sections-huge", "F", [(NOZ + ("sections",), 100_000_000)], "nozzle.sections"),
    cfg("load-eng-D_n-negative-definite", "F", [(E0 + ("D_n",), [[-1e3, 0, 0], [0, -1e3, 0], [0, 0, 0]])], "D_n"),
    cfg("load-eng-K_n-negative-definite", "F", [(E0 + ("K_n",), [[-1e6, 0, 0], [0, 0, 0], [0, 0, 0]])], "K_n"),
    cfg("load-act-parallel-to-axis", "F", [(A0 + ("engine_point",), [0.75, 1.0, 0.45])], "E1-pitch"),
    cfg("load-act-line-through-gimbal", "F", [(A0 + ("structure_point",), [0.75, 0.0, 0.0]),
                                                (A0 + ("engine_point",), [-0.75, 0.0, 0.0])], "actuators[E1-pitch]"),
    cfg("load-act-both-on-one-axis", "F", [(A1 + ("structure_point",), [0.75, 0.3, 0.45]),
                                             (A1 + ("engine_point",), [0.75, 0.3, -0.55])], "E1"),
    cfg("load-eng-pitch-along-engine-axis", "F", [(E0 + ("pitch_axis",), [0.0, 0.0, 1.0])], "pitch_axis"),
    raw("load-file-latin1", "name = 'caf\u00e9'\nkind = 'simplex'\n".encode("latin-1"), "UTF-8"),
    raw("load-file-utf16", "name = 'x'\nkind = 'simplex'\n".encode("utf-16"), "UTF-8"),
    raw("load-file-binary", bytes(range(256)) * 4, "UTF-8"),
]
ROWS = ROWS + LOAD_TIME_ROWS


def _snapshot(d: Path) -> dict:
    return {str(p.relative_to(d)): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
            for p in sorted(d.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def existing_report(tmp_path_factory):
    """A real, complete report from an earlier good run."""
    d = tmp_path_factory.mktemp("good") / "report"
    assert cli.main(["verify", "--case", "rs25-simplex", "--out", str(d)]) == 0
    return d, _snapshot(d)


def _argv(argv, cfg_path, out, work):
    return [a.replace("{cfg}", str(cfg_path)).replace("{out}", str(out)).replace("{dir}", str(work)) for a in argv]


def _write_config(base, muts, data, path: Path):
    if data is not None:
        path.write_bytes(data)
    elif base is not None:
        doc = BASES[base]
        for p, v in muts:
            doc = mutate(doc, p, v)
        path.write_text(dumps(doc), encoding="utf-8")
    else:
        path.write_text("", encoding="utf-8")


def test_there_are_at_least_150_classes():
    ids = [r.id for r in ROWS]
    assert len(ids) == len(set(ids)) and len(ids) >= 150, len(ids)


@pytest.mark.parametrize("base,muts,data,argv,expect", ROWS)
def test_bad_input_exits_2_naming_the_field_and_writes_nothing(base, muts, data, argv, expect, tmp_path, capsys,
                                                                monkeypatch, existing_report, request):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    cfg_path = work / "case.toml"
    _write_config(base, muts, data, cfg_path)
    report, before = existing_report
    # even rows aim --out at an existing good report, odd rows at a directory that does not exist yet
    use_existing = ROWS.index(next(r for r in ROWS if r.id == request.node.callspec.id)) % 2 == 0
    out = report if use_existing else tmp_path / "new-report"
    t0 = time.perf_counter()
    code = cli.main(_argv(argv, cfg_path, out, work))
    dt = time.perf_counter() - t0
    err = capsys.readouterr().err
    assert code == 2, err
    assert expect in err, err
    assert "Traceback" not in err
    assert dt < 10.0
    assert _snapshot(report) == before                          # the earlier report is untouched
    assert not (tmp_path / "new-report").exists()               # no report directory created
    assert sorted(p.name for p in work.iterdir()) == ["case.toml"]   # nothing written beside


@pytest.mark.slow
@pytest.mark.parametrize("argv,expect", [
    (["frf", "--case", "rs25-simplex", "-n", "0"], "-n"),
    (["modes", "--case", "rs25-simplex", "--case", "single-engine"], "--case"),
    (["verify", "--config", "{cfg}", "--out", "{out}"], "[analysis].residual"),
    (["frobnicate"], "frobnicate"),
])
def test_bad_input_through_a_real_process(argv, expect, tmp_path):
    cfg_path = tmp_path / "case.toml"
    cfg_path.write_text(dumps(mutate(BASES["F"], AN + ("residual",), "no")), encoding="utf-8")
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-m", "verification.cli", *_argv(argv, cfg_path, out, tmp_path)],
                       capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert r.returncode == 2, r.stderr
    assert expect in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()
