"""The approaches the supervisor runs, by name and number (paper section 2.2 and issues 14 and 23), and the
groups of them that share a behaviour. Plain names only, so that a launcher can read them without loading
the robot model."""

from __future__ import annotations

APPROACH_NUMBERS: dict[str, int] = {
    "optimal": 1,  # optimal scaling of dynamic safety zones (paper 2.2.1)
    "linear_search": 2,  # linear search of the stop time (paper 2.2.2)
    "static": 3,  # static zones (paper 2.2.3)
    "speed_scaling": 4,  # slow down instead of stopping, Approach 1's check (issue 14, speed_scaling.py)
    "pfl_scaling": 5,  # SSM with power and force limiting (issue 23, pfl_zones.py, body_regions.py)
}
# Approaches 4 and 5 command a speed override (/ssm/speed_override; the executor follows it)
SPEED_OVERRIDE_APPROACHES: tuple[str, ...] = ("speed_scaling", "pfl_scaling")
# Approaches whose zones are sized per pair with the pair's direction and the lead motion (Approach 1's)
PER_PAIR_APPROACHES: tuple[str, ...] = ("optimal", "pfl_scaling")
