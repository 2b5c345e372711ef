"""Tests of :mod:`catapult.model.parameters`: metadata, the parameter vector, TOML round trips, validation, and
the physical plausibility of the defaults (ideal-expulsion bound, static gap, lateral ratio, damping).
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
import subprocess
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from catapult.model import parameters as pm
from catapult.model.levitation_fit import static_gap
from catapult.model.parameters import CatapultConfig, ConfigError, ReleaseMode, default_config

GROUP_TYPES = {f.name: f.type for f in dataclasses.fields(CatapultConfig)}
ALL_FIELDS = [
    (group, f) for group in GROUP_TYPES for f in dataclasses.fields(getattr(CatapultConfig(), group))
]
MU0 = 4e-7 * math.pi  # vacuum permeability [H/m] (pre-2019 exact value; the 2019 value differs by 1e-10)


def _id(item: tuple[str, dataclasses.Field]) -> str:
    return f"{item[0]}.{item[1].name}"


# -- metadata ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("item", ALL_FIELDS, ids=_id)
def test_every_field_has_unit_doc_range_and_source(item: tuple[str, dataclasses.Field]) -> None:
    group, f = item
    meta = f.metadata
    for key in ("unit", "doc", "source"):
        assert isinstance(meta[key], str) and meta[key].strip(), f"{group}.{f.name} lacks {key}"
    for key in ("min", "max", "min_inclusive", "max_inclusive"):
        assert key in meta
    if not isinstance(f.default, ReleaseMode):
        # The default lies inside its own range.
        if meta["min"] is not None:
            assert f.default >= meta["min"] if meta["min_inclusive"] else f.default > meta["min"]
        if meta["max"] is not None:
            assert f.default <= meta["max"] if meta["max_inclusive"] else f.default < meta["max"]


@pytest.mark.parametrize("group", list(GROUP_TYPES))
def test_docstring_lists_every_field_with_its_unit(group: str) -> None:
    kind = type(getattr(CatapultConfig(), group))
    doc = inspect.getdoc(kind) or ""
    assert "Attributes\n----------" in doc
    attributes = doc.split("Attributes\n----------")[1]
    for f in dataclasses.fields(kind):
        line = next((ln for ln in attributes.splitlines() if re.search(rf"\b{f.name}\b.* : ", ln)), None)
        assert line is not None, f"{group}.{f.name} missing from the Attributes section"
        body = attributes.split(line, 1)[1].split("\n")[1]
        assert f"[{f.metadata['unit']}" in body, f"{group}.{f.name}: unit [{f.metadata['unit']}] not documented"


def test_describe_lists_name_value_unit_source() -> None:
    text = pm.describe(CatapultConfig())
    for group, f in ALL_FIELDS:
        line = next(ln for ln in text.splitlines() if ln.startswith(f"{group}.{f.name} "))
        assert f.metadata["unit"] in line and f.metadata["source"] in line
    assert "end_of_powered" in text


# -- parameter vector ------------------------------------------------------------------------------------------


def test_p_names_match_model_vector() -> None:
    config = CatapultConfig()
    p = pm.model_vector(config)
    assert pm.MODEL_GROUPS == ("environment", "track", "cart", "levitation", "uav")
    expected = [
        f"{group}.{f.name}" for group in pm.MODEL_GROUPS for f in dataclasses.fields(getattr(config, group))
    ]
    assert list(pm.P_NAMES) == expected
    # 57, deck 3, keel 3, tail 2, elevator, hold 6, hook 4, ripple 5, fade 2
    assert len(set(pm.P_NAMES)) == len(pm.P_NAMES) == p.shape[0] == 82
    assert p.dtype == np.float64
    for i, name in enumerate(pm.P_NAMES):
        group, key = name.split(".")
        assert p[i] == getattr(getattr(config, group), key)
        assert pm.p_index(name) == i
    assert not any(n.startswith(("motor.", "launch.")) for n in pm.P_NAMES)


def test_p_index_unknown_name() -> None:
    with pytest.raises(KeyError, match=re.escape("did you mean cart.mass_kg")):
        pm.p_index("cart.mas_kg")


def test_model_vector_follows_with_values() -> None:
    config = pm.with_values(CatapultConfig(), {"cart.mass_kg": 5.0, "levitation.discs_per_container": 3})
    p = pm.model_vector(config)
    assert p[pm.p_index("cart.mass_kg")] == 5.0
    assert p[pm.p_index("levitation.discs_per_container")] == 3.0
    assert config.uav == CatapultConfig().uav


# -- TOML ------------------------------------------------------------------------------------------------------


def test_defaults_round_trip_through_toml(tmp_path: Path) -> None:
    path = tmp_path / "config.toml"
    assert pm.save_config(CatapultConfig(), path) is True
    assert pm.save_config(CatapultConfig(), path) is False  # unchanged file is left untouched
    loaded = pm.load_config(path)
    assert loaded == CatapultConfig()
    assert np.array_equal(pm.model_vector(loaded), pm.model_vector(CatapultConfig()))
    assert pm.config_from_dict(pm.config_to_dict(CatapultConfig())) == CatapultConfig()


def test_packaged_default_toml_is_current(tmp_path: Path) -> None:
    path = tmp_path / "default.toml"
    pm.save_config(CatapultConfig(), path)
    packaged = resources.files("catapult").joinpath("data", "default.toml").read_bytes()
    assert packaged == path.read_bytes(), "catapult/data/default.toml is stale: rewrite it with save_config"


_SAFE_FIELDS = [
    (g, f)
    for g, f in ALL_FIELDS
    if not isinstance(f.default, ReleaseMode)
    and "inertia" not in f.name
    and f.name not in ("uav_thrust_N", "max_thrust_N", "brake_force_N", "max_brake_force_N", "mass_kg")
    # fields with a cross-field bound (the UAV rides above the containers, its keel above the deck): tested
    # on their own
    and f"{g}.{f.name}" not in ("uav.cg_z_m", "uav.hook_z_m", "cart.container_z_m", "cart.deck_z_m",
                                "uav.underside_z_m", "uav.underside_front_x_m", "uav.underside_rear_x_m",
                                "uav.mount_pitch_rad")
]


@st.composite
def one_valid_change(draw: st.DrawFn) -> tuple[str, float | int]:
    group, f = draw(st.sampled_from(_SAFE_FIELDS))
    meta = f.metadata
    if isinstance(f.default, int):
        return f"{group}.{f.name}", draw(st.integers(int(meta["min"]), int(meta["max"])))
    value = draw(
        st.floats(
            meta["min"],
            meta["max"],
            exclude_min=not meta["min_inclusive"],
            exclude_max=not meta["max_inclusive"],
            allow_nan=False,
        )
    )
    return f"{group}.{f.name}", value


@settings(max_examples=100, deadline=None)
@given(one_valid_change())
def test_any_valid_value_round_trips_exactly(change: tuple[str, float | int]) -> None:
    import tempfile

    name, value = change
    config = pm.with_values(CatapultConfig(), {name: value})
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "c.toml"
        pm.save_config(config, path)
        assert pm.load_config(path) == config
    group, key = name.split(".")
    assert getattr(getattr(config, group), key) == value


def test_partial_toml_keeps_defaults(tmp_path: Path) -> None:
    path = tmp_path / "partial.toml"
    path.write_text('[cart]\nmass_kg = 5\n\n[launch]\nrelease = "speed"\n', encoding="utf-8")
    config = pm.load_config(path)
    assert config.cart.mass_kg == 5.0 and isinstance(config.cart.mass_kg, float)
    assert config.launch.release is ReleaseMode.SPEED
    assert config.cart.inertia_xx_kgm2 == pm.Cart().inertia_xx_kgm2
    assert config.uav == pm.UAV() and config.levitation == pm.Levitation()
    assert pm.load_config(_write(tmp_path, "")) == CatapultConfig()


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "c.toml"
    path.write_text(text, encoding="utf-8")
    return path


# -- validation ------------------------------------------------------------------------------------------------


def test_unknown_group_and_key_are_named_with_the_allowed_ones(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"unknown group 'carts' \(did you mean 'cart'\?\); allowed: environment"):
        pm.config_from_dict({"carts": {}})
    with pytest.raises(ConfigError, match=r"unknown key in \[cart\] 'cart.mas_kg'.*allowed: mass_kg, inertia_xx") as e:
        pm.load_config(_write(tmp_path, "[cart]\nmas_kg = 4.0\n"))
    assert e.value.field == "cart.mas_kg"
    with pytest.raises(ConfigError, match=re.escape("unknown key in [uav] 'uav.colour'")):
        pm.with_values(CatapultConfig(), {"uav.colour": 1.0})
    with pytest.raises(ConfigError, match=re.escape("unknown group 'rotor.rpm'")):
        pm.with_values(CatapultConfig(), {"rotor.rpm": 1.0})


def assert_refusal(error: pytest.ExceptionInfo, field: str, value: str, *expected: str) -> None:
    """The refusal names the field and the value the user wrote and says what was expected (each part in
    the message, whatever the wording around them), and carries the field for programmatic use."""
    message = str(error.value)
    assert f"{field} = {value}" in message, message
    for part in expected:
        assert part in message, f"{part!r} missing from {message!r}"
    assert error.value.field == field


@pytest.mark.parametrize(
    ("name", "value", "shown", "expected"),
    [
        ("cart.mass_kg", -1.0, "-1.0", ("(0, 1000]", "kg")),
        ("cart.mass_kg", 0, "0", ("(0, 1000]", "kg")),
        ("environment.gravity_mps2", 31.0, "31.0", ("(0, 30]", "m/s^2")),
        ("levitation.field_factor", 0.0, "0.0", ("(0, 10]",)),
        ("levitation.discs_per_container", 0, "0", ("[1, 100]",)),
        ("track.base_inclination_rad", 2.0, "2.0", ("(-1.5708, 1.5708)", "rad")),
        ("levitation.vertical_damping_Nspm", -5.0, "-5.0", ("[0, 10000]", "N s/m")),
    ],
)
def test_out_of_range_names_field_value_and_range(name: str, value: float, shown: str,
                                                  expected: tuple[str, ...]) -> None:
    with pytest.raises(ConfigError) as e:
        pm.with_values(CatapultConfig(), {name: value})
    assert_refusal(e, name, shown, *expected)


@pytest.mark.parametrize(
    ("value", "shown", "expected"),
    [
        ("heavy", "'heavy'", "a number"),
        (True, "True", "a number"),
        ([4.0], "[4.0]", "a number"),
        (float("nan"), "nan", "a finite number"),
        (float("inf"), "inf", "a finite number"),
    ],
)
def test_non_numbers_and_non_finite_are_rejected(value: object, shown: str, expected: str) -> None:
    with pytest.raises(ConfigError) as e:
        pm.config_from_dict({"cart": {"mass_kg": value}})
    assert_refusal(e, "cart.mass_kg", shown, expected)


def test_toml_type_errors_name_the_field(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=re.escape("cart.mass_kg = 'four': expected a number")) as e:
        pm.load_config(_write(tmp_path, '[cart]\nmass_kg = "four"\n'))
    assert str(e.value).startswith(str(tmp_path))
    with pytest.raises(ConfigError, match="expected an integer"):
        pm.load_config(_write(tmp_path, "[levitation]\ndiscs_per_container = 4.5\n"))
    with pytest.raises(ConfigError, match="finite"):
        pm.load_config(_write(tmp_path, "[cart]\nmass_kg = nan\n"))
    with pytest.raises(ConfigError, match="cart: expected a table"):
        pm.load_config(_write(tmp_path, "cart = 4\n"))


def test_release_must_be_a_known_option() -> None:
    message = "launch.release = 'later': expected one of 'end_of_powered', 'speed', 'hook_force'"
    with pytest.raises(ConfigError, match=re.escape(message)):
        pm.config_from_dict({"launch": {"release": "later"}})
    config = pm.with_values(CatapultConfig(), {"launch.release": ReleaseMode.HOOK_FORCE})
    assert config.launch.release is ReleaseMode.HOOK_FORCE
    assert pm.config_to_dict(config)["launch"]["release"] == "hook_force"


def test_unreadable_and_invalid_toml(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read configuration"):
        pm.load_config(tmp_path / "missing.toml")
    with pytest.raises(ConfigError, match="not valid TOML"):
        pm.load_config(_write(tmp_path, "[cart\nmass_kg = 4\n"))


def test_cross_field_checks() -> None:
    # 0.025 + 0.06 < 0.2: the principal moments break I_3 <= I_1 + I_2.
    with pytest.raises(ConfigError, match=re.escape("(0.025, 0.06, 0.2) kg m^2 violate the triangle inequality")):
        pm.with_values(CatapultConfig(), {"cart.inertia_yy_kgm2": 0.06, "cart.inertia_zz_kgm2": 0.2})
    with pytest.raises(ConfigError, match=r"uav central inertia principal moments .* not all positive"):
        pm.with_values(CatapultConfig(), {"uav.inertia_xz_kgm2": 0.2})
    message = "launch.uav_thrust_N = 13.0: expected a value <= uav.max_thrust_N"
    with pytest.raises(ConfigError, match=re.escape(message)):
        pm.with_values(CatapultConfig(), {"launch.uav_thrust_N": 13.0})
    with pytest.raises(ConfigError, match=re.escape("launch.brake_force_N = 350.0")):
        pm.with_values(CatapultConfig(), {"launch.brake_force_N": 350.0})
    with pytest.raises(ConfigError, match=re.escape("cart.mass_kg = -1.0")):
        pm.Cart(mass_kg=-1.0)  # the groups validate on construction too


def test_combined_mass_properties() -> None:
    config = CatapultConfig()
    mp = pm.combined_mass_properties(config)
    cart, uav = config.cart, config.uav
    assert mp.mass == cart.mass_kg + uav.mass_kg
    # S = m_B r_B (the cart's own centre of mass is the pole).
    np.testing.assert_allclose(mp.static_moment, uav.mass_kg * np.array([uav.cg_x_m, uav.cg_y_m, uav.cg_z_m]),
                               atol=1e-15)
    # I_y about the cart's centre: cart I_y + UAV I_y (a pitch of the mount leaves I_y unchanged)
    # + m_B (x_B^2 + z_B^2) (parallel-axis theorem).
    expected = cart.inertia_yy_kgm2 + uav.inertia_yy_kgm2 + uav.mass_kg * (uav.cg_x_m**2 + uav.cg_z_m**2)
    assert mp.inertia[1, 1] == pytest.approx(expected, rel=1e-14)


def test_a_pitched_mount_turns_the_uav_inertia_like_its_mass_points() -> None:
    # Independent of R_c/s: a cloud of point masses, mirror-symmetric in y_c (so I_xy = I_yz = 0, as the schema
    # has it), whose inertia is computed by its definition J = sum m (|r|^2 1 - r r^T) twice: in axes c, which
    # gives the UAV's fields, and in axes s after placing every point along the pitched axes, the nose x_c
    # pointing up (z down) by the mount pitch: e_x = (cos a, 0, -sin a), e_z = (sin a, 0, cos a). The combined
    # body must hold the second, moved to the UAV's centre of mass by the parallel-axis theorem.
    rng = np.random.default_rng(7)
    half = rng.uniform([-0.5, 0.05, -0.1], [0.5, 0.4, 0.1], size=(6, 3))
    points = np.vstack([half, half * [1.0, -1.0, 1.0]])
    masses = np.tile(rng.uniform(0.1, 0.3, size=6), 2)
    points -= masses @ points / masses.sum()  # about the cloud's centre of mass

    def tensor(r: np.ndarray) -> np.ndarray:
        return sum(m * (v @ v * np.eye(3) - np.outer(v, v)) for m, v in zip(masses, r, strict=True))

    j_c = tensor(points)
    pitch = 0.3
    c, s = math.cos(pitch), math.sin(pitch)
    axes = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    j_s = tensor(points @ axes)  # row k: x e_x + y e_y + z e_z
    config = pm.with_values(CatapultConfig(), {
        "uav.mass_kg": float(masses.sum()), "uav.mount_pitch_rad": pitch, "uav.inertia_xx_kgm2": j_c[0, 0],
        "uav.inertia_yy_kgm2": j_c[1, 1], "uav.inertia_zz_kgm2": j_c[2, 2], "uav.inertia_xz_kgm2": -j_c[0, 2]})
    cart, uav = config.cart, config.uav
    r = np.array([uav.cg_x_m, uav.cg_y_m, uav.cg_z_m])
    j_cart = np.diag([cart.inertia_xx_kgm2, cart.inertia_yy_kgm2, cart.inertia_zz_kgm2])
    expected = j_cart + j_s + masses.sum() * (r @ r * np.eye(3) - np.outer(r, r))
    assert abs(j_c[0, 2]) > 1e-3 and abs(j_s[0, 2] - j_c[0, 2]) > 1e-3  # the pitch does change the products
    np.testing.assert_allclose(pm.combined_mass_properties(config).inertia, expected, rtol=1e-12, atol=1e-14)


def test_a_hook_below_the_containers_is_refused() -> None:
    # z_s is down and the containers' undersides ride on the rails: a hook at or below them would be in the rails.
    below = CatapultConfig().cart.container_z_m + 0.01
    with pytest.raises(ConfigError, match=re.escape(f"uav.hook_z_m = {below!r}: expected a value < cart.container_z_m")
                       ) as info:
        pm.with_values(CatapultConfig(), {"uav.hook_z_m": below})
    assert info.value.field == "uav.hook_z_m"


def test_numeric_layer_imports_neither_sympy_nor_casadi() -> None:
    code = (
        "import sys, catapult.model.parameters, catapult.model.mass_properties, catapult.model.levitation_fit\n"
        "bad = [m for m in ('sympy', 'casadi') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr


# -- physical plausibility of the defaults --------------------------------------------------------------------


def _container_coefficient(lev: pm.Levitation) -> float:
    """A_c by the formula of derivation.levitation, written out here independently."""
    area_ratio = (lev.disc_diameter_m / lev.reference_disc_diameter_m) ** 2
    thickness_ratio = lev.disc_thickness_m / lev.reference_disc_thickness_m
    return lev.discs_per_container * area_ratio * thickness_ratio * lev.field_factor * lev.reference_force_N


def test_zero_gap_force_per_disc_is_below_the_ideal_expulsion_bound() -> None:
    lev = pm.Levitation()
    per_disc = _container_coefficient(lev) / lev.discs_per_container
    # B^2 / (2 mu0) at 0.5 T on one 21 mm disc (data README: ~99 kPa, ~34 N).
    bound = 0.5**2 / (2.0 * MU0) * math.pi * (lev.disc_diameter_m / 2.0) ** 2
    assert bound == pytest.approx(34.45, rel=1e-3)
    assert per_disc == pytest.approx(18.22, rel=1e-3)  # hand value: 131.708 * 0.49 * 8/17 * 0.6
    assert per_disc < bound


def _static_gap_brentq(config: CatapultConfig) -> float:
    lev, g = config.levitation, config.environment.gravity_mps2
    a_c = _container_coefficient(lev)
    weight = (config.cart.mass_kg + config.uav.mass_kg) * g

    def excess(h: float) -> float:
        ell, hc = lev.decay_length_m, lev.field_cooling_height_m
        fz = a_c * (math.exp(-h / ell) - math.exp(-(h + hc) / (2 * ell)))
        return 4.0 * fz - weight

    return brentq(excess, 0.002, 0.020, xtol=1e-15, rtol=1e-15)


def test_static_gap_is_a_few_millimetres() -> None:
    config = CatapultConfig()
    gap = _static_gap_brentq(config)
    # Requirement: the loaded cart levitates at a few millimetres (paper section 2); found 10.007 mm.
    assert 0.002 < gap < 0.020
    assert gap == pytest.approx(0.0100068, rel=1e-5)
    lev = config.levitation
    load = (config.cart.mass_kg + config.uav.mass_kg) * config.environment.gravity_mps2 / 4.0
    closed = static_gap(load, _container_coefficient(lev), lev.decay_length_m, lev.field_cooling_height_m)
    assert closed == pytest.approx(gap, rel=1e-12)


def test_lateral_ratio_and_damping_at_the_static_gap() -> None:
    config = CatapultConfig()
    lev = config.levitation
    h, a_c = _static_gap_brentq(config), _container_coefficient(lev)
    ell, hc = lev.decay_length_m, lev.field_cooling_height_m
    # -grad of the potential of derivation.levitation written out: g(dy) weakens the frozen image.
    c_lat, dy = lev.lateral_coefficient, 0.005
    guide = math.exp(-c_lat * dy**2 / (8 * ell**2))
    fz = a_c * (math.exp(-h / ell) - math.exp(-(h + hc) / (2 * ell)) * guide)
    fy = c_lat / (2 * ell) * a_c * math.exp(-(h + hc) / (2 * ell)) * guide * dy
    # Data README: lateral / levitation force 0.12 to 0.15 for field-cooled samples (at 5 mm offset); the
    # source field says 0.13 and a lateral stiffness of 0.39 kN/m.
    assert 0.12 <= fy / fz <= 0.15
    assert fy / fz == pytest.approx(0.13, abs=0.005)
    lateral_stiffness = c_lat / (2 * ell) * a_c * math.exp(-(h + hc) / (2 * ell))
    assert lateral_stiffness == pytest.approx(390.0, rel=0.02)
    # Vertical damping ratio of one container carrying a quarter of the weight: ~10 % assumed.
    stiffness = a_c * (math.exp(-h / ell) / ell - math.exp(-(h + hc) / (2 * ell)) / (2 * ell))
    share = (config.cart.mass_kg + config.uav.mass_kg) / 4.0
    zeta = lev.vertical_damping_Nspm / (2.0 * math.sqrt(stiffness * share))
    assert 0.08 < zeta < 0.12
    assert stiffness == pytest.approx(1700.0, rel=0.03)  # the source's "stiffness 1.7 kN/m"
    # Lateral: "~10 % of critical laterally (stiffness 0.39 kN/m, 1.5 kg share)".
    zeta_lateral = lev.lateral_damping_Nspm / (2.0 * math.sqrt(lateral_stiffness * share))
    assert 0.08 < zeta_lateral < 0.12


def test_uav_below_the_rails_is_rejected() -> None:
    # z_s is down (paper section 4): a UAV centre of mass below the containers' undersides would sit under
    # the rails. The message names the field, the value and the bound.
    with pytest.raises(ConfigError, match=re.escape("uav.cg_z_m = 0.5: expected a value < cart.container_z_m")):
        pm.with_values(CatapultConfig(), {"uav.cg_z_m": 0.5})


def test_configuration_pickles_round_trip() -> None:
    # The group classes are built from the schema (catapult.contract.schema) but live in catapult.model.parameters under
    # their own names, so a configuration crosses process boundaries (studies on other processes).
    import pickle

    config = pm.with_values(CatapultConfig(), {"cart.mass_kg": 5.0, "launch.release": "speed"})
    assert pickle.loads(pickle.dumps(config)) == config
    assert type(config.cart).__module__ == "catapult.model.parameters" and type(config.cart).__qualname__ == "Cart"


def test_default_config_is_one_frozen_instance_of_the_defaults() -> None:
    # Reference: CatapultConfig() itself (dataclass equality, field by field); shared safely because frozen.
    assert default_config() == CatapultConfig()
    assert default_config() is default_config()
    with pytest.raises(dataclasses.FrozenInstanceError):
        default_config().cart.mass_kg = 1.0  # type: ignore[misc]


def _readme_study_tables() -> str:
    """The ``[uncertainty]`` / ``[requirements]`` example of README.md (the tables it suggests for ``--config``)."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    blocks = re.findall(r"```toml\n(.*?)```", readme, re.S)
    study = [b for b in blocks if "[uncertainty]" in b]
    assert study, "README.md has no [uncertainty] example"
    return study[0]


def test_a_configuration_holding_the_study_tables_serves_every_command(tmp_path: Path) -> None:
    # Issue 21, item 7: the README puts [uncertainty] in the --config file; simulate and optimize (load_config)
    # then failed with "unknown group 'uncertainty'". The study tables are recognised and left to the study.
    path = tmp_path / "my.toml"
    path.write_text("[launch]\nacceleration_mps2 = 12.5\n\n" + _readme_study_tables())
    config = pm.load_config(path)
    assert config.launch.acceleration_mps2 == 12.5
    assert config == pm.config_from_dict({"launch": {"acceleration_mps2": 12.5}})
    from catapult.studies.uncertainty import load_study

    study = load_study(None, path)  # the same file read by montecarlo --config: its tables are the study's
    assert study.config == config and "cart.mass_kg" in study.fields


@pytest.mark.parametrize("text", ["uncertainty = 3\n", "requirements = [1, 2]\n"])
def test_a_study_table_that_is_not_a_table_is_refused_naming_it(tmp_path: Path, text: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    name = text.split()[0]
    refusal = rf"^{re.escape(str(path))}: {name} = .*: expected the \[{name}\] table"
    with pytest.raises(ConfigError, match=refusal) as info:
        pm.load_config(path)
    assert info.value.field == name


def test_the_projection_reads_each_entry_from_the_field_it_is_named_after() -> None:
    # One projection serves the simulator and the optimiser: every entry of their vectors that names a schema field
    # holds that field's value read straight from the configuration (getattr, the reference), the model vector
    # is the run of p's names, and an entry that is neither given nor a field is refused naming it.
    from catapult.optimal_control import LaunchProblem
    from catapult.optimal_control.layouts import PROBLEM_VECTOR
    from catapult.simulate.thrust import HELD_THRUST, LAUNCH_VECTOR, launch_vector

    config = pm.with_values(CatapultConfig(), {"motor.force_factor": 0.97, "cart.mass_kg": 41.5,
                                               "motor.copper_loss_WpN2": 0.02})

    def field(name: str) -> float:
        group, _, key = name.partition(".")
        return float(getattr(getattr(config, group), key))

    from catapult.contract.schema import P

    assert np.array_equal(pm.config_vector(config, P), pm.model_vector(config))
    for layout, vector in ((LAUNCH_VECTOR, launch_vector(config, uav_thrust_N=12.0)),
                           (PROBLEM_VECTOR, LaunchProblem(config).parameters())):
        named = layout.unpack(vector)
        for name in layout.names:
            if name == "launch.uav_thrust_N" and layout is LAUNCH_VECTOR:
                assert float(named[name]) == 12.0  # the override replaces the field
            elif "." in name and not name.startswith("weight."):
                assert float(named[name]) == field(name), name
    assert float(LAUNCH_VECTOR.unpack(launch_vector(config))[HELD_THRUST]) == 0.0
    with pytest.raises(ConfigError, match=r"'motor\.no_such_field': expected a numeric configuration field") as info:
        pm.config_vector(config, _layout_with("motor.no_such_field"))
    assert info.value.field == "motor.no_such_field"
    with pytest.raises(ConfigError, match=r"'launch\.release'"):  # a field, but not a number
        pm.config_value(config, "launch.release")


def _layout_with(name: str):
    from catapult.contract.layout import Entry, Layout

    return Layout("v", [Entry(name, "-", doc="an entry no configuration field holds")])
