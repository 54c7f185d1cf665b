"""V5: geometry-derived actuator lines of action, the same in every formulation.

Structure-side and engine-side attach points, lines of action ``p = (b - a)/|b - a|`` and moment
arms ``p . (axis x (b - G))`` from the hardware description (closed form), the Pinocchio frames and
stroke Jacobian ``G(0) = dL/dq``, the Exudyn markers and the FE patch centroids; and the rigid-mode
``gamma`` of the FE modal data against ``G(0)`` times the modes' gimbal angles.
"""
from __future__ import annotations

import numpy as np

from .. import tolerances as tol
from ..checks import CaseResult, bound_check


def v5(f, res: CaseResult):
    """``f``: the case's formulations (mesh, modal, exudyn, kinematics)."""
    from multibody.exudyn_model import marker_points

    hw, mesh, modal, kin = f.hardware, f.mesh, f.modal, f.kinematics
    mk = marker_points(f.exudyn)
    q0 = kin.neutral()
    a_pin, b_pin = kin.attach_points(q0)
    p_pin = kin.lines_of_action(q0)
    G0 = kin.stroke_jacobian(q0)          # (m, 2 n_e)
    rows = []
    worst = {"a": 0.0, "b": 0.0, "p": 0.0, "fem": 0.0, "arm": 0.0}
    for j, act in enumerate(hw.actuators):
        eng = hw.engine(act.engine)
        a_fem = mesh.node_set(f"attach:{act.name}").centroid(mesh.nodes)
        ex_a, ex_b, ex_p = (np.asarray(mk["actuators"][act.name][k]) for k in ("a", "b", "p"))
        arms = [float(act.line_of_action @ np.cross(ax, act.engine_point - eng.gimbal))
                for ax in (eng.pitch_axis, eng.yaw_axis)]
        e0 = list(hw.engine_names).index(eng.name)
        worst["a"] = max(worst["a"], np.abs(a_pin[j] - act.structure_point).max(), np.abs(ex_a - act.structure_point).max())
        worst["fem"] = max(worst["fem"], np.abs(a_fem - act.structure_point).max())
        worst["b"] = max(worst["b"], np.abs(b_pin[j] - act.engine_point).max(), np.abs(ex_b - act.engine_point).max())
        worst["p"] = max(worst["p"], np.abs(p_pin[j] - act.line_of_action).max(), np.abs(ex_p - act.line_of_action).max())
        worst["arm"] = max(worst["arm"], max(abs(G0[j, 2 * e0 + k] - arms[k]) for k in range(2)))
        rows.append([act.name, act.engine, *np.round(act.structure_point, 6), *np.round(act.engine_point, 6),
                     *np.round(act.line_of_action, 6), round(arms[0], 6), round(arms[1], 6),
                     float(np.abs(a_fem - act.structure_point).max()), float(np.abs(ex_a - act.structure_point).max())])
    res.tables["geometry"] = {"columns": ["actuator", "engine", "a_x", "a_y", "a_z", "b_x", "b_y", "b_z", "p_x", "p_y",
                                          "p_z", "arm pitch m", "arm yaw m", "|a_FEM - a| m", "|a_Exudyn - a| m"],
                              "rows": rows}
    for key, what, srcs in (("a", "structure attach points a", "Pinocchio frames / Exudyn markers"),
                            ("fem", "structure attach points a", "FEM patch weighted centroids"),
                            ("b", "engine attach points b", "Pinocchio frames / Exudyn markers"),
                            ("p", "lines of action p", "Pinocchio / Exudyn markers"),
                            ("arm", "moment arms p.(axis x (b - G))", "Pinocchio stroke Jacobian G(0)")):
        res.checks.append(bound_check("V5", f"{what}: largest deviation", "m" if key != "p" else "1", worst[key],
                                      "absolute", tol.V5_ABS_M if key != "p" else tol.V5_REL,
                                      "hardware description" if key != "arm" else "closed form", srcs))
    # rigid-mode gamma against the Pinocchio stroke Jacobian times the modes' gimbal angles
    nr = modal.n_rigid
    beta = np.zeros((2 * len(hw.engines), nr))
    for i, e in enumerate(modal.engines):
        beta[2 * i:2 * i + 2] = np.linalg.pinv(e.axes) @ e.psi_tilde[:, :nr]
    g_pin = (G0 @ beta).T                 # (nr, m)
    err = float(np.abs(modal.gamma[:nr] - g_pin).max() / np.abs(g_pin).max())
    res.checks.append(bound_check("V5", "rigid-mode gamma vs Pinocchio stroke Jacobian x gimbal angles", "1", err,
                                  "relative", tol.V5_REL, "Pinocchio G(0) beta_k", "FEM modal gamma"))
