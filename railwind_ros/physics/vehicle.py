"""Vehicle parameters for the quasi-static analysis (the 2-D model of Fig. 4).

A vehicle is one YAML file in ``railwind_ros/data/vehicles/`` (``model-103.yaml``, ``e233.yaml``);
every value carries its unit and source and is read with
:func:`railwind_ros.physics.params.quantity`.
A top-level ``multibody:`` section, if present, belongs to the multibody model and is ignored here.

Example:
    >>> v = load_vehicle("model-103")
    >>> v.body_mass_kg
    14.64
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from railwind_ros.data import data_path
from railwind_ros.physics.params import ParameterError, load_yaml, quantity

GRAVITY_MPS2 = 9.80665
"""Standard gravity (ISO 80000-3), m/s^2."""


@dataclass(frozen=True)
class Vehicle:
    """Sourced parameters of one vehicle, SI units.

    Suspension values are per bogie, i.e. for the half car body of Hibino's 2-D model (Fig. 4).

    Attributes:
        name: vehicle name (the file stem).
        side_area_m2: side area of the car body, A (Eqs. 7-9).
        body_height_m: height of the car body, H0 (Eq. 9).
        body_length_m: length of the car body, L0.
        body_mass_kg: mass of the whole car body, m_B.
        bogie_mass_kg: mass of one bogie including its two wheelsets, m_T.
        contact_distance_m: distance between the two wheel-rail contact points, G.
        h_gb_m: height of the car-body centre of gravity above rail, h_GB.
        h_gt_m: height of the bogie centre of gravity above rail, h_GT.
        h_bc_m: height of the wind-force centre above rail, h_BC: the point at which F_S acts
            and about which M_R is taken (h_c of Eq. B3).
        h1_m: distance from the car-body centre of gravity down to the axle springs, h_1.
        h2_m: distance from the car-body centre of gravity down to the air springs, h_2.
        axle_spring_stiffness_per_side_n_per_m: vertical stiffness of the axle springs on one
            side of one bogie (sum over its two axle boxes).
        axle_spring_half_spacing_m: half the lateral distance between the axle springs, b_ps.
        air_spring_vertical_stiffness_n_per_m: vertical stiffness of one air spring, K_zs.
        air_spring_lateral_stiffness_n_per_m: lateral stiffness of one air spring, K_ys.
        air_spring_half_spacing_m: half the lateral distance between the air springs, b_ss.
        lateral_stop_clearance_m: free play before the lateral bump stop engages.
        lateral_stop_stiffness_n_per_m: stiffness of the lateral bump stop once engaged.
        vertical_stop_clearance_m: free play before a vertical bump stop engages.
        vertical_stop_stiffness_n_per_m: stiffness of one vertical bump stop, K_zs2.
        vertical_stop_half_spacing_m: half the lateral distance between the vertical bump
            stops, b_vbs.
        lateral_vibration_coefficient: a in F_V = a (m_B/2) g V/V_max (Eq. 13).
        max_speed_mps: V_max of F_V (Eq. 13), also the top of the safe-speed search.
        source_path: the file the values came from.
    """

    name: str
    side_area_m2: float
    body_height_m: float
    body_length_m: float
    body_mass_kg: float
    bogie_mass_kg: float
    contact_distance_m: float
    h_gb_m: float
    h_gt_m: float
    h_bc_m: float
    h1_m: float
    h2_m: float
    axle_spring_stiffness_per_side_n_per_m: float
    axle_spring_half_spacing_m: float
    air_spring_vertical_stiffness_n_per_m: float
    air_spring_lateral_stiffness_n_per_m: float
    air_spring_half_spacing_m: float
    lateral_stop_clearance_m: float
    lateral_stop_stiffness_n_per_m: float
    vertical_stop_clearance_m: float
    vertical_stop_stiffness_n_per_m: float
    vertical_stop_half_spacing_m: float
    lateral_vibration_coefficient: float
    max_speed_mps: float
    source_path: str = ""

    # Fields that must be strictly positive, and those that may be zero.
    _POSITIVE = (
        "side_area_m2",
        "body_height_m",
        "body_length_m",
        "body_mass_kg",
        "bogie_mass_kg",
        "contact_distance_m",
        "h_gb_m",
        "h_bc_m",
        "axle_spring_stiffness_per_side_n_per_m",
        "axle_spring_half_spacing_m",
        "air_spring_vertical_stiffness_n_per_m",
        "air_spring_lateral_stiffness_n_per_m",
        "air_spring_half_spacing_m",
        "max_speed_mps",
    )
    _NON_NEGATIVE = (
        "h_gt_m",
        "h1_m",
        "h2_m",
        "lateral_stop_clearance_m",
        "lateral_stop_stiffness_n_per_m",
        "vertical_stop_clearance_m",
        "vertical_stop_stiffness_n_per_m",
        "vertical_stop_half_spacing_m",
        "lateral_vibration_coefficient",
    )

    def __post_init__(self) -> None:
        """Reject non-physical values.

        Raises:
            ParameterError: a value that must be positive (non-negative) is not.
        """
        where = self.source_path or self.name
        for f in self._POSITIVE:
            v = getattr(self, f)
            if not (math.isfinite(v) and v > 0.0):
                raise ParameterError(f"{where}: {f} = {v!r} must be a positive finite number")
        for f in self._NON_NEGATIVE:
            v = getattr(self, f)
            if not (math.isfinite(v) and v >= 0.0):
                raise ParameterError(f"{where}: {f} = {v!r} must be a non-negative finite number")

    @property
    def half_body_weight_n(self) -> float:
        """Weight of half the car body, (m_B/2) g, in N."""
        return 0.5 * self.body_mass_kg * GRAVITY_MPS2

    @property
    def static_wheel_load_n(self) -> float:
        """Static wheel load P0 = (m_B/2 + m_T) g / 2 of Eq. (14), in N (one side of one bogie)."""
        return 0.5 * (0.5 * self.body_mass_kg + self.bogie_mass_kg) * GRAVITY_MPS2

    @property
    def e_m(self) -> float:
        """e = h_BC - h_GB, height of the wind-force centre above the car-body centre of gravity."""
        return self.h_bc_m - self.h_gb_m


_SECTIONS: dict[str, tuple[tuple[str, str, str, str], ...]] = {
    # section: (yaml key, unit, Vehicle field, label) ...
    "body": (
        ("side_area", "m^2", "side_area_m2", "A"),
        ("height", "m", "body_height_m", "H0"),
        ("length", "m", "body_length_m", "L0"),
        ("mass", "kg", "body_mass_kg", "m_B"),
        ("h_gb", "m", "h_gb_m", "h_GB"),
        ("h1", "m", "h1_m", "h_1"),
        ("h2", "m", "h2_m", "h_2"),
        ("h_bc", "m", "h_bc_m", "h_BC"),
    ),
    "bogie": (
        ("mass", "kg", "bogie_mass_kg", "m_T"),
        ("h_gt", "m", "h_gt_m", "h_GT"),
    ),
    "track": (("contact_distance", "m", "contact_distance_m", "G"),),
    "suspension": (
        (
            "axle_spring_vertical_stiffness_per_side",
            "N/m",
            "axle_spring_stiffness_per_side_n_per_m",
            "",
        ),
        ("axle_spring_lateral_half_spacing", "m", "axle_spring_half_spacing_m", ""),
        ("air_spring_vertical_stiffness", "N/m", "air_spring_vertical_stiffness_n_per_m", "K_zs"),
        ("air_spring_lateral_stiffness", "N/m", "air_spring_lateral_stiffness_n_per_m", "K_ys"),
        ("air_spring_lateral_half_spacing", "m", "air_spring_half_spacing_m", "b_ss"),
        ("lateral_bump_stop_clearance", "m", "lateral_stop_clearance_m", ""),
        ("lateral_bump_stop_stiffness", "N/m", "lateral_stop_stiffness_n_per_m", ""),
        ("vertical_bump_stop_clearance", "m", "vertical_stop_clearance_m", ""),
        ("vertical_bump_stop_stiffness", "N/m", "vertical_stop_stiffness_n_per_m", "K_zs2"),
        ("vertical_bump_stop_lateral_half_spacing", "m", "vertical_stop_half_spacing_m", "b_vbs"),
    ),
    "qsa": (
        ("lateral_vibration_coefficient", "1", "lateral_vibration_coefficient", ""),
        ("max_speed", "m/s", "max_speed_mps", ""),
    ),
}


def available_vehicles() -> list[str]:
    """Return the names of the bundled vehicles (file stems in ``data/vehicles``), sorted."""
    folder = data_path("vehicles")
    return sorted(p.stem for p in folder.glob("*.yaml"))


def vehicle_file(name_or_path: str | Path) -> Path:
    """The file of a bundled vehicle (by name) or a vehicle file (by path).

    Raises:
        ParameterError: no such file or bundled vehicle.
    """
    text = str(name_or_path)
    if text.endswith((".yaml", ".yml")) or "/" in text or "\\" in text:
        path = Path(text)
        if not path.is_file():
            raise ParameterError(f"vehicle file {path} does not exist")
        return path
    path = data_path("vehicles", f"{text}.yaml")
    if not path.is_file():
        known = ", ".join(available_vehicles()) or "none"
        raise ParameterError(f"unknown vehicle {text!r} (known vehicles: {known})")
    return path


def vehicle_from_mapping(doc: dict[str, Any], *, name: str, where: str = "") -> Vehicle:
    """Build a :class:`Vehicle` from a parsed vehicle document.

    Args:
        doc: the YAML mapping (sections ``body``, ``bogie``, ``track``, ``suspension``, ``qsa``;
            any other top-level key such as ``multibody`` is ignored).
        name: fallback vehicle name if ``doc`` has no ``name``.
        where: file name for error messages.

    Raises:
        ParameterError: a section or field is missing, has no source, the wrong unit, or a
            non-physical value.
    """
    values: dict[str, Any] = {}
    for section, fields in _SECTIONS.items():
        node = doc.get(section)
        if not isinstance(node, dict):
            raise ParameterError(f"{where}: missing section {section!r}")
        for key, unit, attr, _label in fields:
            values[attr] = quantity(node, key, unit, where=f"{where}: {section}")
    vehicle_name = str(doc.get("name") or name)
    return Vehicle(name=vehicle_name, source_path=where, **values)


def load_vehicle(name_or_path: str | Path) -> Vehicle:
    """Load a vehicle by bundled name (``"e233"``) or by path to a YAML file.

    Raises:
        ParameterError: unknown vehicle (the message lists the known ones), unreadable file, or a
            missing / unsourced / wrong-unit field.
    """
    path = vehicle_file(name_or_path)
    doc = load_yaml(path)
    return vehicle_from_mapping(doc, name=path.stem, where=str(path))
