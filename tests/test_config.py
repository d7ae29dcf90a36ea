"""Configuration layer: presets, TOML files, overrides, key table and error messages."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from solver.params import Bearing
from wlbfmu import ConfigError, InputError, config_keys, config_to_dict, load_config, presets

#: Relative tolerance for values that pass through a unit conversion (degrees, TOML text).
REL = 1e-12

#: docs/model.md §10 Table 1 (simulation bearing), in config keys and units.
TABLE1 = {
    "geometry.radius": 45e-3,
    "geometry.length": 90e-3,
    "geometry.clearance": 0.1e-3,
    "grooves.count": 8,
    "grooves.depth": 2.0e-3,
    "grooves.width_deg": 10.5,
    "surface.roughness": 1e-6,
    "bush.modulus": 2.32e9,
    "bush.poisson": 0.27,
    "bush.thickness": 3e-3,
    "lubricant.density": 1000.0,
    "lubricant.viscosity": 0.001,
    "dynamics.journal_mass": 50.0,
    "dynamics.bush_mass": 100.0,
    "dynamics.support_stiffness": 5.18e9,
    "dynamics.damping_ratio": 0.01,
}

#: docs/model.md §10 Table 4 (propulsion test rig), plus the preset's named [A] assumptions.
RIG = {
    "geometry.radius": 40e-3,
    "geometry.length": 320e-3,
    "geometry.clearance": 0.15e-3,
    "bush.modulus": 10e6,
    "bush.poisson": 0.47,
    "bush.thickness": 10e-3,
    "grooves.count": 8,
    "grooves.depth": 5e-3,
    "grooves.width_deg": 15.0,
    "surface.roughness": 3.5e-6,
    "lubricant.density": 1000.0,
    "dynamics.support_stiffness": 2.2e7,
    "dynamics.damping_ratio": 0.1,
    # [A] assumptions of the rig preset (not in the paper)
    "dynamics.journal_mass": 30.0,
    "dynamics.bush_mass": 20.0,
    "bush.hardness": 5e6,
    "surface.asperity_radius": 50e-6,
}
#: σβD of the rig preset ([A], docs/model.md §6 range 0.03–0.05).
RIG_SIGMA_BETA_D = 0.04

#: Every key the brief requires (besides whole sections such as journal.*, checked below).
REQUIRED_KEYS = [
    "geometry.radius", "geometry.length", "geometry.clearance", "grooves.count", "grooves.depth",
    "grooves.width_deg", "grooves.offset_deg", "surface.roughness", "surface.asperity_radius",
    "surface.asperity_density", "surface.summit_std_ratio", "bush.modulus", "bush.poisson",
    "bush.thickness", "bush.hardness", "bush.deformation", "lubricant.viscosity",
    "lubricant.density", "grid.n_theta", "grid.n_axial", "grid.theta_start_deg",
    "dynamics.friction",
]
REQUIRED_SECTIONS = ["journal", "film", "contact", "regime", "tolerances", "dynamics"]


def test_presets_listed() -> None:
    assert {"table1", "rig"} <= set(presets())


def test_default_preset_is_solver_defaults() -> None:
    assert load_config() == Bearing()
    assert load_config("table1") == Bearing()


@pytest.mark.parametrize(("preset", "table"), [("table1", TABLE1), ("rig", RIG)])
def test_preset_matches_model_table(preset: str, table: dict[str, float]) -> None:
    values = config_to_dict(load_config(preset))
    for key, expected in table.items():
        assert values[key] == pytest.approx(expected, rel=REL), key


def test_rig_asperity_population() -> None:
    s = load_config("rig").surface
    assert s.roughness * s.asperity_radius * s.asperity_density == pytest.approx(RIG_SIGMA_BETA_D, rel=REL)


def test_rig_radians() -> None:
    assert load_config("rig").grooves.width == pytest.approx(math.radians(15.0), rel=REL)


def test_required_keys_exist() -> None:
    keys = {k.key for k in config_keys()}
    assert set(REQUIRED_KEYS) <= keys
    sections = {key.partition(".")[0] for key in keys}
    assert set(REQUIRED_SECTIONS) <= sections
    assert "grooves.width" not in keys  # radians are not exposed; degrees are


def test_keys_cover_every_dataclass_field() -> None:
    import dataclasses

    keys = [k.key for k in config_keys()]
    n_fields = sum(len(dataclasses.fields(getattr(Bearing(), s.name))) for s in dataclasses.fields(Bearing))
    assert len(keys) == len(set(keys)) == n_fields


def test_key_metadata() -> None:
    table = {k.key: k for k in config_keys()}
    assert table["geometry.radius"].unit == "m"
    assert table["geometry.radius"].type == "float"
    assert table["grid.n_theta"].type == "int"
    assert table["grooves.offset_deg"].type == "float | None"
    assert table["grooves.width_deg"].unit == "deg"
    assert table["grooves.width_deg"].default == pytest.approx(10.5, rel=REL)
    assert "friction.mu" in table["dynamics.friction"].doc


def test_every_field_declares_its_unit_and_the_docstring_agrees() -> None:
    """Units are field metadata; the numpydoc docstrings, written separately, say the same."""
    import dataclasses
    import inspect
    import re

    from solver.params import UNIT

    for section in dataclasses.fields(Bearing):
        cls = type(getattr(Bearing(), section.name))
        doc = inspect.cleandoc(cls.__doc__ or "")
        for f in dataclasses.fields(cls):
            unit = f.metadata[UNIT]
            numeric = isinstance(f.default, int | float) and not isinstance(f.default, bool)
            assert bool(unit) == (numeric or f.default is None), (cls.__name__, f.name, unit)
            # the first bracket of the field's numpydoc entry that is not the assumption mark [A]
            entry = re.search(rf"^{f.name} : .*\n((?: .*\n?)*)", doc, re.MULTILINE)
            brackets = [b for b in re.findall(r"\[([^\]]+)\]", entry.group(1) if entry else "") if b != "A"]
            if brackets:
                assert brackets[0] == unit, (cls.__name__, f.name)
    table = {k.key: k for k in config_keys()}
    assert table["journal.modulus"].unit == "Pa"  # E_j = 210 GPa (docs/model.md §6); no docstring entry
    assert table["bush.deformation"].unit == table["grid.symmetry"].unit == ""


def test_toml_file_overrides_preset(tmp_path: Path) -> None:
    path = tmp_path / "b.toml"
    path.write_text('preset = "rig"\n[geometry]\nclearance = 0.2e-3\n[grid]\nn_theta = 80\n')
    b = load_config(config=path)
    assert b.geometry.clearance == 0.2e-3
    assert b.grid.n_theta == 80
    assert b.geometry.radius == pytest.approx(RIG["geometry.radius"], rel=REL)  # from the rig base


def test_toml_dotted_keys_and_int_for_float(tmp_path: Path) -> None:
    path = tmp_path / "b.toml"
    path.write_text("lubricant.density = 998\ngrooves.width_deg = 12\n")
    b = load_config(config=path)
    assert b.lubricant.density == 998.0
    assert isinstance(b.lubricant.density, float)
    assert b.grooves.width == pytest.approx(math.radians(12.0), rel=REL)


def test_overrides_win_over_file(tmp_path: Path) -> None:
    path = tmp_path / "b.toml"
    path.write_text("[grid]\nn_theta = 80\n")
    assert load_config(config=path, overrides=["grid.n_theta=96"]).grid.n_theta == 96


def test_conflicting_presets(tmp_path: Path) -> None:
    path = tmp_path / "b.toml"
    path.write_text('preset = "rig"\n')
    with pytest.raises(ConfigError, match="conflicts"):
        load_config("table1", config=path)
    assert load_config("rig", config=path) == load_config("rig")


def test_set_strings_parse_to_field_types() -> None:
    b = load_config(overrides=["geometry.clearance=1.2e-4", "grid.n_theta = 48", "bush.deformation=rigid"])
    assert b.geometry.clearance == 1.2e-4
    assert b.grid.n_theta == 48
    assert isinstance(b.grid.n_theta, int)
    assert b.bush.deformation == "rigid"


def test_mapping_overrides() -> None:
    b = load_config(overrides={"surface.roughness": 0, "grid.n_axial": "21"})
    assert b.surface.roughness == 0.0
    assert b.surface.smooth
    assert b.grid.n_axial == 21


def test_degree_keys_convert() -> None:
    b = load_config(overrides=["grooves.width_deg=12", "grooves.offset_deg=5", "grid.theta_start_deg=-90"])
    assert b.grooves.width == pytest.approx(math.radians(12.0), rel=REL)
    assert b.grooves.offset == pytest.approx(math.radians(5.0), rel=REL)
    assert b.grid.theta_start == pytest.approx(-math.pi / 2, rel=REL)
    d = config_to_dict(b)
    assert d["grooves.offset_deg"] == pytest.approx(5.0, rel=REL)
    assert load_config(overrides=["grooves.offset_deg=auto"]).grooves.offset is None


def test_friction_alias() -> None:
    assert load_config(overrides=["friction.mu=0.298"]).dynamics.friction == 0.298
    assert load_config(overrides={"dynamics.friction": 0.3}).dynamics.friction == 0.3


def test_round_trip_through_dict() -> None:
    rig = load_config("rig")
    again = config_to_dict(load_config(overrides=config_to_dict(rig)))
    for key, value in config_to_dict(rig).items():
        assert again[key] == (pytest.approx(value, rel=REL) if isinstance(value, float) else value), key


def test_unknown_key_suggests_close_match() -> None:
    with pytest.raises(ConfigError, match=r"geometry\.clerance") as info:
        load_config(overrides=["geometry.clerance=1e-4"])
    assert "geometry.clearance" in str(info.value)
    with pytest.raises(ConfigError, match=r"grooves\.width_deg"):
        load_config(overrides=["grooves.width=0.2"])


def test_unknown_key_in_file_names_file(tmp_path: Path) -> None:
    path = tmp_path / "b.toml"
    path.write_text("[geometry]\nradious = 0.04\n")
    with pytest.raises(ConfigError, match=r"geometry\.radious") as info:
        load_config(config=path)
    assert "geometry.radius" in str(info.value)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    ("override", "expected"),
    [("grid.n_theta=4.5", "integer"), ("geometry.radius=big", "number"), ("grooves.count=x", "integer")],
)
def test_bad_type(override: str, expected: str) -> None:
    key, _, value = override.partition("=")
    with pytest.raises(ConfigError, match=expected) as info:
        load_config(overrides=[override])
    assert key in str(info.value)
    assert value in str(info.value)


def test_bad_type_not_a_string() -> None:
    with pytest.raises(ConfigError, match=r"bush\.deformation"):
        load_config(overrides={"bush.deformation": 3})
    with pytest.raises(ConfigError, match=r"grid\.n_theta"):
        load_config(overrides={"grid.n_theta": True})


def test_out_of_range_names_key_and_range() -> None:
    with pytest.raises(InputError) as info:
        load_config(overrides=["geometry.clearance=-1"])
    assert info.value.name == "geometry.clearance"
    assert "geometry.clearance" in str(info.value)
    assert "(0, 0.0045] m" in str(info.value)  # 0 < C <= 0.1 R_B


def test_every_declared_range_names_its_key() -> None:
    """A field's declared range (solver.params.RANGE) is checked under its configuration key.

    The key is the Bearing field of the section and the section's field (``film.gap_floor`` for
    ``FilmModel.gap_floor``): a NaN must be refused under that name, with the declared bounds.
    """
    import dataclasses

    from solver.params import RANGE

    checked = 0
    for section in dataclasses.fields(Bearing):
        cls = type(getattr(Bearing(), section.name))
        for f in dataclasses.fields(cls):
            if RANGE not in f.metadata:
                continue
            lo, hi = f.metadata[RANGE][:2]
            bad = math.nan if f.type != "int" else hi + 1
            with pytest.raises(InputError) as info:
                cls(**{f.name: bad})
            assert info.value.name == f"{section.name}.{f.name}"
            assert f"{lo:g}, {hi:g}" in info.value.expected
            checked += 1
    assert checked == 32  # the fields with a fixed range (params.py); a lost declaration shows here


def test_open_upper_bound() -> None:
    """bush.poisson lies in [0, 0.5): 0.5 itself is refused, naming the open bound; 0.499 is taken."""
    with pytest.raises(InputError) as info:
        load_config(overrides=["bush.poisson=0.5"])
    assert str(info.value) == "bush.poisson = 0.5 is invalid: expected a number in [0, 0.5)"
    assert load_config(overrides=["bush.poisson=0.499"]).bush.poisson == 0.499


def test_out_of_range_degrees_in_degrees() -> None:
    with pytest.raises(InputError) as info:
        load_config(overrides=["grooves.width_deg=50"])  # pitch of 8 grooves is 45°
    assert info.value.name == "grooves.width_deg"
    assert info.value.value == pytest.approx(50.0, rel=REL)
    assert "45] deg" in str(info.value)


def test_unknown_preset_lists_presets() -> None:
    with pytest.raises(ConfigError, match="nosuch") as info:
        load_config("nosuch")
    assert "rig" in str(info.value)
    assert "table1" in str(info.value)


def test_malformed_toml(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[geometry\nradius = 0.04\n")
    with pytest.raises(ConfigError, match="invalid TOML") as info:
        load_config(config=path)
    assert "bad.toml" in str(info.value)
    assert "line 1" in str(info.value)  # tomllib's message


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(config=tmp_path / "none.toml")


def test_override_without_equals() -> None:
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        load_config(overrides=["geometry.clearance"])

