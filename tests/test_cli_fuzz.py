"""Property-based: mutated valid configs never give a traceback.

Hypothesis (derandomized, bounded) mutates the rs25-simplex and single-engine cases: it replaces
values by other types, signs and magnitudes, deletes keys and adds keys, one to three times, and
runs the cheap commands on the result (``simplex``; ``geometry``) and the preflight of
``verify``/``modes``/... (load, :func:`preflight.check_case`, :func:`preflight.suspicious`).  The
exit code is always 0, 1 or 2, never 3 (internal error), and nothing prints a traceback.  Nothing
here meshes: the preflight stops before any computation.

Integers are drawn from [-1000, 1000]: a nozzle with 10^8 sections is refused only on the lower
branch (bounded allocation), and the single-engine nozzle is given 64 sections so that each
example's trimesh mass properties take milliseconds.
"""
from __future__ import annotations

import string

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from masv.validation import ValidationError
from verification import cli, preflight
from verification.cases import load_case_file

from tests.toml_text import DELETE, dumps, embedded_case_doc, mutate

BASES = {"simplex": embedded_case_doc("rs25-simplex"), "geometry": embedded_case_doc("single-engine")}
BASES["geometry"]["hardware"]["engines"][0]["nozzle"] = {"sections": 64}
FIELD_NAMES = ["K_ac", "A_p", "zeta_v", "tau_d", "J_n", "K_L", "R", "maxh", "fem_modes", "zeta", "residual",
               "step_h", "mass", "cg", "gimbal", "thrust", "sections", "params", "nozzle", "bogus"]


def _paths(node, prefix=()):
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, prefix + (i,))
    return out



scalars = st.one_of(
    st.integers(-1000, 1000),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, -1.0, 0.5, 1.0, 1e-12, 1e12]),
    st.booleans(),
    st.text(alphabet=string.ascii_letters + string.digits + "_-. []", max_size=8),
)
values = st.one_of(scalars, st.lists(scalars, max_size=4), st.lists(st.lists(scalars, max_size=3), max_size=3),
                   st.dictionaries(st.sampled_from(FIELD_NAMES), scalars, max_size=3))


def _get(doc, path):
    for k in path:
        doc = doc[k]
    return doc


@st.composite
def mutated(draw, base):
    doc = BASES[base]
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(doc)
        kind = draw(st.sampled_from(["replace", "delete", "add", "scale", "retype"]))
        if kind == "add":
            tables = [()] + [p for p in paths if isinstance(_get(doc, p), dict)]
            p = draw(st.sampled_from(tables))
            doc = mutate(doc, p + (draw(st.sampled_from(FIELD_NAMES)),), draw(values))
            continue
        if not paths:
            break
        p = draw(st.sampled_from(paths))
        old = _get(doc, p)
        if kind == "delete":
            doc = mutate(doc, p, DELETE)
        elif kind == "replace":
            doc = mutate(doc, p, draw(values))
        elif kind == "scale" and isinstance(old, (int, float)) and not isinstance(old, bool):
            f = draw(st.sampled_from([-1.0, 0.0, 1e-9, 1e9, 1.5, -1e-3]))
            new = old * f if isinstance(old, float) else int(max(-1000, min(1000, old * f)))
            doc = mutate(doc, p, new)
        elif kind == "retype":
            doc = mutate(doc, p, draw(st.sampled_from([str(old), [old], {"value": 1.0}, True])))
    return doc


def _preflight_code(path, quick) -> int:
    try:
        case = load_case_file(path)
        preflight.check_case(case, quick)
        preflight.suspicious(case, quick)
        return 0
    except ValidationError:
        return 2


def _run(tmp_path_factory, base, doc, quick, capsys):
    p = tmp_path_factory.mktemp("fuzz") / "case.toml"
    text = dumps(doc)
    p.write_text(text, encoding="utf-8")
    assert _preflight_code(p, quick) in (0, 2)
    code = cli.main([base, "--config", str(p)])
    err = capsys.readouterr().err
    assert code in (0, 1, 2), (text, err)
    assert "Traceback" not in err and "internal error" not in err, (text, err)


FUZZ = settings(max_examples=60, derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


@pytest.mark.slow
@FUZZ
@given(doc=mutated("simplex"), quick=st.booleans())
def test_mutated_simplex_case_never_gives_a_traceback(doc, quick, tmp_path_factory, capsys):
    _run(tmp_path_factory, "simplex", doc, quick, capsys)


@pytest.mark.slow
@FUZZ
@given(doc=mutated("geometry"), quick=st.booleans())
def test_mutated_single_engine_case_never_gives_a_traceback(doc, quick, tmp_path_factory, capsys):
    _run(tmp_path_factory, "geometry", doc, quick, capsys)
