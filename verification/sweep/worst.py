"""The K worst samples of a sweep, rebuilt from the hardware and cross-verified.

FEM cases: the sample's parameters are put back into the case itself (actuator parameters and
thrust in the hardware, the load-stiffness scale as the structure's Young's modulus ``E -> s E``,
the damping ratio and the cutoff in the settings), every formulation is rebuilt by
``verification.formulations.build`` (a new FEM, MASV, Exudyn and its linearisation) and the
suite's V6-V9 compare MASV and Exudyn.  Two more checks (``SW``) compare the sweep's row (MASV on
the scaled modal data, see :mod:`verification.sweep.variant`) with MASV on the rebuilt FEM: the
pendulum and load-resonance frequencies and the least phase margin.
Simplex cases: V1 and V2 (simplex matrices against MASV and the closed forms, Eqs. 9-10) on the
sample's actuator and ``K_L -> s K_L``.

Each verification is one Dask task (they run in parallel on the sweep's cluster); figures come
back as PNG bytes.
"""
from __future__ import annotations

import dataclasses
import io
import math

import numpy as np

from masv.plots import caption_of

from .engine import col
from .variant import Variant, apply

#: Tolerances of the sweep-against-rebuild checks: frequencies (relative) and the least phase
#: margin (deg).  The rebuilt FEM has the same mesh and shapes; only the eigen-solution's
#: rounding differs.
SW_FREQ_REL = 1e-6
SW_PM_DEG = 0.01


def worst_indices(rows, metric: str, k: int) -> list[int]:
    """Indices (into ``rows``) of the ``k`` smallest values of ``metric`` (a column base name),
    rows with an error or a NaN metric left out."""
    from .engine import SUMMARY_OUTPUTS

    unit = dict(SUMMARY_OUTPUTS)[metric]
    c = col(metric, unit)
    ok = [i for i, r in enumerate(rows) if not r["error"] and not math.isnan(r[c])]
    return sorted(ok, key=lambda i: (rows[i][c], i))[:k]


def _sample_values(params, values) -> dict:
    return {p.kind: float(v) for p, v in zip(params, values) if p.kind in ("load_stiffness_scale", "zeta")}


def rebuilt_case(case, settings, variant: Variant, params, values):
    """``(case, settings)`` with the sample's parameters in the hardware and the settings."""
    modal, acts, cutoff = apply(variant, params, values)
    scal = _sample_values(params, values)
    s = scal.get("load_stiffness_scale", 1.0)
    if case.kind == "simplex":
        load = case.simplex[1]
        return dataclasses.replace(case, simplex=(acts[modal.actuator_names[0]], load.replace(K_L=load.K_L * s))), settings
    hw = case.hardware
    if hw.structure.imported and s != 1.0:     # its stiffness is in the file: never rebuilt silently unscaled
        from masv.validation import ValidationError
        raise ValidationError("load_stiffness_scale", "the structure is an imported model: its FEM cannot be rebuilt "
                                                      "with E scaled; sweep the load stiffness on the modal data only")
    thrust = {e.name: e.thrust for e in modal.engines}
    mat = hw.structure.material
    hw2 = dataclasses.replace(
        hw, actuators=tuple(dataclasses.replace(a, params=acts[a.name]) for a in hw.actuators),
        engines=tuple(dataclasses.replace(e, thrust=thrust[e.name]) for e in hw.engines),
        structure=dataclasses.replace(hw.structure, material=dataclasses.replace(mat, E=mat.E * s)))
    damping = settings.damping
    if "zeta" in scal:          # a sampled constant modal ratio: the design option of SPEC 4.4
        damping = dataclasses.replace(damping, model="modal", zeta=scal["zeta"])
    st2 = dataclasses.replace(settings, damping=damping, cutoff_hz=cutoff)
    return dataclasses.replace(case, hardware=hw2, analysis=st2, quick={}), st2


def _png(fig) -> bytes:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return buf.getvalue()


def verify_sample(case, settings, variant: Variant, params, values, row: dict) -> dict:
    """Rebuild one sample and run the cross-checks (module docstring).  Runs on a worker; returns
    ``{"checks": [Check.as_dict()], "findings": [...], "figures": {name: png}, "captions": {name: text},
    "passed", "error"}``."""
    from masv.analysis import load_resonance_modes, pendulum_modes

    from ..checks import CaseResult, absolute_check, relative_check
    from ..suite import closed_loop, simplex, stability, structure, time_response

    case2, st2 = rebuilt_case(case, settings, variant, params, values)
    res = CaseResult(case.name)
    try:
        if case.kind == "simplex":
            act, load = case2.simplex
            s = simplex.build_simplex(act, load)
            simplex.v1(s, res)
            simplex.v2(s, res)
            model = s.masv
        else:
            from ..formulations import build, unloaded

            f = build(case2, st2, kinematics=False)
            structure.v6(f, res)
            structure.v7(f, res)
            closed_loop.v8(f, res, unloaded=lambda: unloaded(f))
            time_response.v9(f, res)
            stability.stability_findings(f.masv, res, f.linear.ss)
            model = f.masv
        n = model.modal.n_gimbal_modes
        src = "MASV on the rebuilt FEM" if case.kind == "fem" else "MASV of the rebuilt simplex case"
        for label, fr in (("pendulum", pendulum_modes(model, n).frequencies_hz),
                          ("load_resonance", load_resonance_modes(model, n).frequencies_hz)):
            for k, x in enumerate(fr):
                res.checks.append(relative_check("SW", f"{label} mode {k + 1} frequency", "Hz", float(x), src,
                                                 row[col(f"{label}_{k + 1}", "Hz")], "sweep row (modified modal data)",
                                                 SW_FREQ_REL))
        from masv.metrics import model_metrics
        pm = model_metrics(model).least_phase_margin_deg
        ref = row[col("least_phase_margin", "deg")]
        if math.isfinite(pm) and math.isfinite(ref):
            res.checks.append(absolute_check("SW", "least loop-break phase margin", "deg", pm, src, ref,
                                             "sweep row (modified modal data)", SW_PM_DEG))
    except Exception as exc:     # a sample that cannot be rebuilt is reported, the others still run
        res.error = f"{type(exc).__name__}: {exc}"
    return {"checks": [c.as_dict() for c in res.checks],
            "findings": [{"text": str(x), "severity": getattr(x, "severity", "info")} for x in res.findings],
            "figures": {name: _png(fig) for name, fig in res.figures.items()},
            "captions": {name: caption_of(fig) for name, fig in res.figures.items()},
            "passed": res.error is None and all(c.passed for c in res.checks),
            "error": res.error or ""}


def verify_worst(client, case, settings, variant: Variant, params, values, rows, indices, progress=None) -> dict:
    """Run :func:`verify_sample` for ``indices`` as Dask tasks; ``{index: result}``."""
    from distributed import as_completed

    futs = {client.submit(verify_sample, case, settings, variant, tuple(params), np.asarray(values[i]), rows[i],
                          pure=False): i for i in indices}
    out = {}
    for fut in as_completed(list(futs)):
        i = futs[fut]
        out[i] = fut.result()
        if progress:
            progress(f"worst sample {i}: rebuilt and verified, {'pass' if out[i]['passed'] else 'FAIL'}"
                     + (f" ({out[i]['error']})" if out[i]["error"] else ""))
    return {i: out[i] for i in indices}
