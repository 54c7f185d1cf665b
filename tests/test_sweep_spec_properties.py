"""The sweep spec reader over generated input (hypothesis): any TOML-shaped document is either a
valid spec or refused with a ValidationError naming a field of the spec, never another
exception; any file's bytes likewise; a valid spec keeps what was written; a sweep beyond the row
limit is refused naming the field that set its size."""
from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from masv.validation import ValidationError
from verification.sweep.spec import (DISTRIBUTIONS, MAX_SWEEP_ROWS, METHODS, METRICS, SweepSpec, load_spec,
                                     n_rows, spec_from_dict)

FIELDS = ("name", "distribution", "low", "high", "mean", "std", "values", "relative", "samples", "method", "seed",
          "metric", "verify_worst", "required_gain_margin_db", "required_phase_margin_deg", "extra")
NAMES = ("actuator.K_ac", "actuator[E1-pitch].k_v", "actuator.zeta_v", "actuator.nope", "thrust", "thrust[E1]",
         "thrust.x", "zeta", "cutoff_hz", "load_stiffness_scale", "bogus", "", "actuator[", "actuator.k_d")

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12), st.floats(allow_nan=True),
                    st.text(max_size=8), st.sampled_from(NAMES + DISTRIBUTIONS + METHODS + METRICS))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.sampled_from(FIELDS), inner, max_size=5)),
                      max_leaves=12)
parameter = st.dictionaries(st.sampled_from(FIELDS), values, max_size=8)
documents = st.one_of(
    values,
    st.fixed_dictionaries({}, optional={"sweep": st.dictionaries(st.sampled_from(FIELDS), values, max_size=6),
                                        "parameter": st.one_of(st.lists(parameter, max_size=4), values),
                                        "extra": values}))


def _field_named(exc: ValidationError) -> bool:
    head = exc.field.split(".")[0].split("[")[0]
    return head in ("spec", "sweep", "parameter")


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(documents)
def test_any_document_is_a_spec_or_a_named_refusal(doc):
    try:
        spec = spec_from_dict(doc)
    except ValidationError as exc:
        assert _field_named(exc), exc
        return
    assert isinstance(spec, SweepSpec) and spec.parameters
    assert n_rows(spec, spec.samples) <= MAX_SWEEP_ROWS


@settings(max_examples=200, deadline=None)
@given(data=st.one_of(st.binary(max_size=300),
                     st.text(alphabet="[]=.\"\n 0123456789abcdefghijklmnopqrstuvwxyz_-,", max_size=200).map(str.encode)))
def test_any_file_is_a_spec_or_a_named_refusal(data, tmp_path_factory):
    p = tmp_path_factory.mktemp("spec") / "sweep.toml"
    p.write_bytes(data)
    try:
        load_spec(p)
    except ValidationError as exc:
        assert str(p) in str(exc)


finite = st.floats(min_value=1e-3, max_value=1e3, allow_nan=False, allow_infinity=False)


@st.composite
def uniform_parameters(draw):
    lo = draw(finite)
    hi = lo * draw(st.floats(min_value=1.01, max_value=100.0))
    name = draw(st.sampled_from(("actuator.K_ac", "actuator.omega_v", "cutoff_hz", "thrust")))
    return {"name": name, "distribution": "uniform", "low": lo, "high": hi}


@settings(max_examples=200, deadline=None)
@given(uniform_parameters(), st.lists(st.lists(finite, min_size=1, max_size=5), max_size=2),
       st.integers(1, 5000), st.sampled_from(METHODS), st.integers(0, 2**31))
def test_a_valid_spec_keeps_what_was_written(cont, grids, samples, method, seed):
    grid_names = ("load_stiffness_scale", "actuator.A_p")
    params = [{"name": n, "distribution": "grid", "values": v} for n, v in zip(grid_names, grids)] + [cont]
    spec = spec_from_dict({"sweep": {"samples": samples, "method": method, "seed": seed}, "parameter": params})
    assert [p.name for p in spec.parameters] == [p["name"] for p in params]
    assert (spec.samples, spec.method, spec.seed) == (samples, method, seed)
    c = spec.continuous[0]
    assert (c.low, c.high) == (cont["low"], cont["high"])
    assert n_rows(spec, samples) == samples * math.prod(len(v) for v in grids)


@settings(max_examples=100, deadline=None)
@given(st.integers(MAX_SWEEP_ROWS + 1, 10**12))
def test_too_many_samples_are_refused_naming_the_field(samples):
    doc = {"sweep": {"samples": samples},
           "parameter": [{"name": "zeta", "distribution": "uniform", "low": 0.01, "high": 0.02}]}
    with pytest.raises(ValidationError) as e:
        spec_from_dict(doc)
    assert e.value.field == "sweep.samples" and f"{MAX_SWEEP_ROWS:,}" in e.value.message
