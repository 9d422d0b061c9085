"""Body-region limits of power and force limiting (ISO/TS 15066 Annex A) and the permissible robot speeds.

Approach 5 (``pfl_scaling``) lets the robot touch a person, as long as the contact stays within the
biomechanical limits of the body region touched. The limits are data (``data/body_regions.yaml``, with
their sources): per region the quasi-static force F, the pressure p, the effective spring constant K and
the effective mass m_H; per human capsule (``capsules.HUMAN_CAPSULE_NAMES``) the regions it covers.

Annex A treats the contact as an inelastic impact of two masses on a spring: the kinetic energy of the
relative motion, E = mu v^2 / 2 with the reduced mass mu = (1/m_H + 1/m_R)^-1 (eq. A.3), is absorbed by the
body region, E = F^2 / (2 K) = (p A)^2 / (2 K) (eq. A.4, A.5). The permissible relative speed is then
(eq. A.6, A.7)

    v_perm = min(F, p A) / sqrt(mu K)

with A the contact area (``contact.contact_area_cm2``; the standard's K is calibrated for 1 cm^2) and the
transient limits ``contact.transient_factor`` x F and x p when ``contact.transient_contact`` (off by
default: this cell has a table, so a hand can be clamped, and ISO/TS 15066 then allows only the
quasi-static limits). m_R is the robot's effective mass (A.4): M / 2 + the payload, with M the moving mass
of the robot model (``robot_mass_kg``). A capsule's permissible speed is the smallest of its regions'. A
region where contact is excluded (skull, face, neck: ``contact_allowed: false``) has v_perm = 0: the
robot must be at rest before any contact, the strict SSM rule. A capsule the file does not map is treated
as such a region (``CapsuleLimits.unmapped``, a warning at start-up).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import yaml

from ssm_supervisor.capsules import HUMAN_CAPSULE_NAMES

PACKAGED_LIMITS = Path(__file__).resolve().parent / "data" / "body_regions.yaml"
REGION_FIELDS = ("contact_allowed", "force_n", "pressure_n_cm2", "spring_n_mm", "mass_kg")
N_PER_MM = 1e3  # K [N/mm] -> [N/m]
CM2 = 1e-4  # A [cm^2] -> [m^2]; p [N/cm^2] -> [N/m^2] is / CM2
NO_REGION = "none"  # the region name of a capsule the file does not map


class BodyRegionError(ValueError):
    """A limits file that cannot be used: the message names the file and the field."""


@dataclass(frozen=True)
class ContactParams:
    """Parameters ``contact.*`` of Approach 5 (``ssm_bringup/config/supervisor_common.yaml``, with sources)."""

    limits_file: str  # body-region limits ("" = the packaged data/body_regions.yaml)
    payload_kg: float  # m_L of ISO/TS 15066 A.4 (m_R = M / 2 + m_L)
    transient_contact: bool  # the transient limits (factor x quasi-static); false: quasi-static (clamping)
    transient_factor: float  # transient / quasi-static limit (ISO/TS 15066 Table A.2 note: 2)
    contact_area_cm2: float  # A of the pressure criterion
    speed_margin: float  # v_perm is checked as (1 - margin) v_perm: the sampling of the speed (README)

    @property
    def limits_path(self) -> Path:
        return Path(self.limits_file) if self.limits_file else PACKAGED_LIMITS


@dataclass(frozen=True)
class BodyRegion:
    """One region of ISO/TS 15066 Table A.2 (SI units)."""

    name: str
    contact_allowed: bool
    force_n: float
    pressure_n_m2: float
    spring_n_m: float
    mass_kg: float


@dataclass(frozen=True)
class CapsuleLimits:
    """Per human capsule (order of ``names``): the governing region and its permissible speed [m/s]."""

    names: tuple[str, ...]
    region: tuple[str, ...]
    speed_m_s: tuple[float, ...]
    robot_mass_kg: float
    unmapped: tuple[str, ...]  # capsules with no region: treated as a no-contact region

    def of(self, capsule_names) -> tuple[tuple[str, ...], tuple[float, ...]]:
        """(regions, v_perm) of the capsules ``capsule_names``."""
        index = {n: i for i, n in enumerate(self.names)}
        i = [index[n] for n in capsule_names]
        return tuple(self.region[k] for k in i), tuple(self.speed_m_s[k] for k in i)


def _number(path, where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise BodyRegionError(f"{path}: {where} must be a finite number, got {value!r}")
    if value <= 0.0:
        raise BodyRegionError(f"{path}: {where} must be > 0, got {value!r}")
    return float(value)


def _region(path, name: str, entry) -> BodyRegion:
    if not isinstance(entry, dict):
        raise BodyRegionError(f"{path}: regions.{name} must be a mapping of {REGION_FIELDS}")
    for key in REGION_FIELDS:
        if key not in entry:
            raise BodyRegionError(f"{path}: regions.{name}.{key} is missing")
    unknown = sorted(set(entry) - set(REGION_FIELDS))
    if unknown:
        raise BodyRegionError(f"{path}: regions.{name}: unknown field(s) {', '.join(unknown)}")
    if not isinstance(entry["contact_allowed"], bool):
        raise BodyRegionError(f"{path}: regions.{name}.contact_allowed must be true or false")
    num = {k: _number(path, f"regions.{name}.{k}", entry[k]) for k in REGION_FIELDS[1:]}
    return BodyRegion(
        name=name,
        contact_allowed=entry["contact_allowed"],
        force_n=num["force_n"],
        pressure_n_m2=num["pressure_n_cm2"] / CM2,
        spring_n_m=num["spring_n_mm"] * N_PER_MM,
        mass_kg=num["mass_kg"],
    )


@functools.lru_cache(maxsize=8)
def load_body_regions(path: Path) -> tuple[dict[str, BodyRegion], dict[str, tuple[str, ...]]]:
    """(regions by name, regions of each capsule) of a limits file; BodyRegionError naming the field."""
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise BodyRegionError(f"{path}: cannot read the body-region limits ({exc})") from exc
    if not isinstance(data, dict) or not isinstance(data.get("regions"), dict):
        raise BodyRegionError(f"{path}: regions is missing (a mapping of region names)")
    if not isinstance(data.get("capsules"), dict):
        raise BodyRegionError(f"{path}: capsules is missing (a mapping of capsule names to region lists)")
    regions = {str(n): _region(path, str(n), e) for n, e in data["regions"].items()}
    capsules: dict[str, tuple[str, ...]] = {}
    for capsule, names in data["capsules"].items():
        if not isinstance(names, list) or not names:
            raise BodyRegionError(f"{path}: capsules.{capsule} must be a non-empty list of regions")
        for n in names:
            if n not in regions:
                raise BodyRegionError(f"{path}: capsules.{capsule}: region {n!r} is missing from regions")
        capsules[str(capsule)] = tuple(str(n) for n in names)
    return regions, capsules


def robot_mass_kg(moving_mass_kg: float, payload_kg: float) -> float:
    """m_R = M / 2 + m_L (ISO/TS 15066 A.4): the robot's effective mass for a transient contact."""
    return 0.5 * float(moving_mass_kg) + float(payload_kg)


def permissible_speed_m_s(region: BodyRegion, robot_mass: float, params: ContactParams) -> float:
    """v_perm = min(F, p A) / sqrt(mu K), mu = (1/m_H + 1/m_R)^-1 (module docstring); 0 where contact is
    excluded."""
    if not region.contact_allowed:
        return 0.0
    factor = params.transient_factor if params.transient_contact else 1.0
    force = factor * min(region.force_n, region.pressure_n_m2 * params.contact_area_cm2 * CM2)
    mu = 1.0 / (1.0 / region.mass_kg + 1.0 / robot_mass)
    return force / math.sqrt(mu * region.spring_n_m)


@functools.lru_cache(maxsize=16)
def capsule_limits(params: ContactParams, moving_mass_kg: float) -> CapsuleLimits:
    """The governing region and v_perm of every human capsule (``HUMAN_CAPSULE_NAMES``): the region of the
    smallest permissible speed among the capsule's; v_perm = 0 (region ``NO_REGION``) when unmapped."""
    regions, capsules = load_body_regions(params.limits_path)
    m_r = robot_mass_kg(moving_mass_kg, params.payload_kg)
    names, governing, speeds, unmapped = [], [], [], []
    for capsule in HUMAN_CAPSULE_NAMES:
        names.append(capsule)
        if capsule not in capsules:
            governing.append(NO_REGION)
            speeds.append(0.0)
            unmapped.append(capsule)
            continue
        # the smallest v_perm; among equals (the no-contact regions) the first listed
        v, name = min(
            ((permissible_speed_m_s(regions[r], m_r, params), r) for r in capsules[capsule]), key=_speed
        )
        governing.append(name)
        speeds.append(v)
    return CapsuleLimits(tuple(names), tuple(governing), tuple(speeds), m_r, tuple(unmapped))


def _speed(entry: tuple[float, str]) -> float:
    return entry[0]


def validate_contact(c: ContactParams, require) -> None:
    """Range checks (``require(ok, name, rule, value)`` raises ParameterError naming the parameter) and the
    limits file (BodyRegionError naming the file and the field)."""
    n = "contact."
    require(0.0 <= c.payload_kg < math.inf, n + "payload_kg", ">= 0 and finite", c.payload_kg)
    require(1.0 <= c.transient_factor < math.inf, n + "transient_factor", ">= 1", c.transient_factor)
    require(0.0 < c.contact_area_cm2 < math.inf, n + "contact_area_cm2", "> 0", c.contact_area_cm2)
    require(0.0 <= c.speed_margin < 1.0, n + "speed_margin", "in [0, 1)", c.speed_margin)
    load_body_regions(c.limits_path)
