"""Every bound of the scenario schema sits where the schema says: at its value exactly.

For each finite bound of a numeric field's :class:`~seapilot.bounds.Range` (``gt``, ``ge``,
``lt``, ``le``), the bound itself is accepted (``ge``, ``le``) or refused (``gt``, ``lt``),
and a value just beyond it is refused, by a :class:`ConfigError` naming that field.
Accepting may still fail a cross-field check of another field (e.g. the sample budget);
only this field's verdict is tested.
"""

import math
from dataclasses import fields

import pytest

from seapilot.errors import ConfigError
from seapilot.io.scenario import SECTIONS, load_scenario

BASE = load_scenario("liu2019").with_overrides(simulation={"seeds": 1, "duration_s": 10.0})


def bounds():
    for section, cls in SECTIONS.items():
        for f in fields(cls):
            kind = f.type if isinstance(f.type, str) else f.type.__name__
            if kind not in ("float", "int"):
                continue
            allowed = f.metadata.get("range")
            if allowed is None:
                continue
            rules = (("gt" if allowed.low_open else "ge", allowed.low),
                     ("lt" if allowed.high_open else "le", allowed.high))
            for rule, bound in rules:
                if math.isfinite(bound):
                    yield pytest.param(section, f.name, kind, rule, bound,
                                       id=f"{section}.{f.name}-{rule}")


def verdict(section, name, value):
    """``(field, message)`` of the error, or None if accepted."""
    try:
        BASE.with_overrides(**{section: {name: value}})
    except ConfigError as exc:
        return exc.field, exc.message
    return None


def refused_by_bound(section, name, value):
    """True if the field's own range check refuses the value (not another check of it,
    such as the RAO table's speed range)."""
    v = verdict(section, name, value)
    return v is not None and v[0] == f"{section}.{name}" and v[1].startswith("must be")


def beyond(bound, kind, rule):
    if kind == "int":
        return bound - 1 if rule in ("gt", "ge") else bound + 1
    return math.nextafter(bound, -math.inf if rule in ("gt", "ge") else math.inf)


@pytest.mark.parametrize(("section", "name", "kind", "rule", "bound"), list(bounds()))
def test_bound_is_exact(section, name, kind, rule, bound):
    field = f"{section}.{name}"
    value = int(bound) if kind == "int" else float(bound)
    refused = refused_by_bound(section, name, value)
    assert refused == (rule in ("gt", "lt")), f"{field} = {value} ({rule} {bound})"
    assert refused_by_bound(section, name, beyond(value, kind, rule)), field


def test_there_are_bounds_of_every_kind():
    rules = {p.values[3] for p in bounds()}
    assert rules == {"gt", "ge", "le"} or rules == {"gt", "ge", "lt", "le"}


def numeric_fields():
    for section, cls in SECTIONS.items():
        for f in fields(cls):
            kind = f.type if isinstance(f.type, str) else f.type.__name__
            if kind in ("float", "int"):
                yield pytest.param(section, f.name, id=f"{section}.{f.name}")


@pytest.mark.parametrize(("section", "name"), list(numeric_fields()))
def test_booleans_are_not_numbers(section, name):
    # TOML's true is a Python bool, an int subclass: it must not pass for 1.
    for value in (True, False):
        v = verdict(section, name, value)
        assert v is not None and v[0] == f"{section}.{name}", (section, name, value, v)


def test_components_name_their_own_parameter_and_the_scenario_its_key():
    # Validation where the parameter lives: the component names its parameter in its unit,
    # the scenario layer the TOML key with the range in the key's unit.
    from dataclasses import replace

    from seapilot.control.baselines import nomoto_from_coefficients
    from seapilot.errors import ParameterError
    from seapilot.models.vessel import YawModel
    from seapilot.sea.waves import ittc_spectrum, naval_vessel_yaw_rao

    with pytest.raises(ParameterError) as exc:
        naval_vessel_yaw_rao()(1.0, 10.0, 0.5)
    assert (exc.value.owner, exc.value.parameter) == ("RaoTable", "speed_m_s")
    assert "got 10.000 m/s" in exc.value.message
    with pytest.raises(ParameterError) as exc:
        nomoto_from_coefficients(replace(YawModel().coefficients, a1=0.0))
    assert (exc.value.owner, exc.value.parameter) == ("YawCoefficients", "a1")
    with pytest.raises(ParameterError) as exc:
        ittc_spectrum(1.0, 1.5, 7.5, period="T2")
    assert exc.value.parameter == "period"
    with pytest.raises(ConfigError) as exc:
        load_scenario("liu2019").with_overrides(vessel={"speed_kn": 20.0})
    assert exc.value.field == "vessel.speed_kn"
    assert str(exc.value).endswith("allowed here: 0.0-17.0 kn")


def test_a_servo_faster_than_rk4_can_follow_is_refused_with_its_key():
    # dt / t_c above RK4's real stability limit (2.785) chatters; 0 is the ideal servo.
    base = load_scenario("liu2019")
    with pytest.raises(ConfigError, match=r"^steering.time_constant_s: .*>= 0.0359 s .*0.02"):
        base.with_overrides(steering={"time_constant_s": 0.02})
    for ok in (0.0, 0.036, 0.8):
        base.with_overrides(steering={"time_constant_s": ok}).steering_machine()
    # the limit follows the step
    base.with_overrides(steering={"time_constant_s": 0.02}, simulation={"dt_s": 0.05})
