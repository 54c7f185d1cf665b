"""The checks of the verification matrix (SPEC Section 8), one module per subject.

Each function takes the formulations of a case (``verification.formulations``) and a
``CaseResult`` and appends its checks, tables, findings and figures (each figure tagged with the
V-id of the checks it supports).  The runner decides the order; nothing here builds a formulation
the case already has.

    simplex      V1, V2   simplex model against its MASV form and the closed forms (Eqs. 9-10)
    fem          V3, V4   FEM against beam theory; exact residual against the sum over all modes
    geometry     V5       attach points, lines of action, moment arms, rigid-mode gamma
    structure    V6, V7   spring eigenfrequencies; load stiffness and static compliance
    closed_loop  V8       closed-loop eigenvalues, frequency responses, loop breaks, diagnosis
    time_response V9      small-step time response, Exudyn nonlinear against MASV linear
    cutoff       V10      convergence with the cutoff, with and without the exact residual
    stability             findings on unstable or barely damped closed-loop modes
"""
