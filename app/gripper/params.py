"""Every physical constant of the BHG-6 model, in one place, with its source.

Frames. The gripper frame G sits on the flange face: z_G is the approach axis (out
of the flange), x_G the closing direction between the two fingers, y_G = z_G x x_G.
Finger "a" stands at -x_G and closes towards +x_G, finger "b" mirrors it. Per finger:

    palm --root_lateral--> knuckle --root_flexion--> proximal --tip--> distal

root_lateral (the PSAJ's ab/adduction) turns about -x_G through the finger root, so
a positive angle swings the fingertip towards +y_G on both fingers. root_flexion
and tip (the PIP) turn in the closing plane; positive closes. The universal joint's
two axes are `axis_offset_m` apart along the finger (paper §II-B).

Bellows (paper §II-C, Table I). Per finger four chambers: `tip` (large, across the
PIP), `root_middle` (large), `root_pos` and `root_neg` (small, beside it). All three
root bellows sit on the outer side of the flexion axis (the synergistic alignment),
so each closes the finger; the two small ones sit either side of the lateral axis,
`root_pos` swinging the tip towards +y_G, `root_neg` towards -y_G.
Table I lists the small bellow's diameters (37.56 / 32.37 mm) above the large
one's (30.5 / 23 mm), against the text ("the lateral muscles had smaller diameter
than the main muscle"); we read the two rows as swapped. Effective area: the mean of
a bellow's outer and inner diameter.

Constants the paper does not give are marked ASSUMPTION with what they were chosen
to match; an experiment that compares against a number one of them was tuned to is
a calibrated comparison, not a reproduction (see the README's paper table).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

CHAMBERS_PER_FINGER = ("tip", "root_middle", "root_pos", "root_neg")
JOINTS_PER_FINGER = ("root_lateral", "root_flexion", "tip")
FINGERS = ("a", "b")


def _disc_area(outer_mm: float, inner_mm: float) -> float:
    d = (outer_mm + inner_mm) / 2 * 1e-3
    return math.pi * d * d / 4


@dataclass(frozen=True)
class BellowSpec:
    length_m: float          # free length (Table I l2 / l2')
    area_m2: float           # effective area
    dead_volume_m3: float    # tubing and fittings between valve and bellow (ASSUMPTION: a few cm^3
    #                          of tubing; not in the paper. With the bellow's own volume it sets
    #                          Holding's air spring, K_air ~ 1/V: `experiment holding_stiffness`)


LARGE_BELLOW = BellowSpec(0.044, _disc_area(37.56, 32.37), 3e-6)
SMALL_BELLOW = BellowSpec(0.039, _disc_area(30.5, 23.0), 2e-6)


@dataclass(frozen=True)
class GeometryParams:
    palm_size_m: tuple[float, float, float] = (0.100, 0.050, 0.045)  # x, y, z (z: flange to finger roots)
    finger_root_x_m: float = 0.035        # |x| of each finger's lateral axis
    axis_offset_m: float = 0.012          # lateral axis -> flexion axis, along the finger
    proximal_length_m: float = 0.070      # flexion axis -> PIP axis
    distal_length_m: float = 0.050        # PIP axis -> fingertip
    link_width_m: float = 0.022           # along y_G
    link_depth_m: float = 0.016           # along the closing direction
    pad_thickness_m: float = 0.004        # silicone (Ecoflex 00-30) on the inner face
    # Where the pads cover each link, as fractions of the link length from its joint.
    # The proximal pad stops 15 mm short of the PIP so the bending distal link clears
    # it up to the tip's joint limit.
    proximal_pad_span: tuple[float, float] = (0.10, 0.78)
    distal_pad_span: tuple[float, float] = (0.15, 0.95)
    # Moment arms of each bellow about the joints it spans (m). ASSUMPTION: chosen with
    # the areas and pressures so that the blocked forces land near Table II, which makes
    # `experiment grasp_force` a calibrated comparison.
    root_flexion_arm_m: float = 0.0112
    root_lateral_arm_m: float = 0.016
    tip_arm_m: float = 0.0070
    # Tool centre point: on the gripper axis, where the fingertips meet in a pinch
    # (palm + axis offset + most of the straight finger).
    tcp_offset_m: float = 0.165


@dataclass(frozen=True)
class MassParams:
    # Total 0.39 kg (paper Table II): palm with valves' fittings, then per finger
    # (ASSUMPTION: the split between palm and links; only the total is given).
    palm_kg: float = 0.200
    knuckle_kg: float = 0.010
    proximal_kg: float = 0.050
    distal_kg: float = 0.030
    pad_kg: float = 0.0025   # each of the two pads per finger

    @property
    def total_kg(self) -> float:
        return self.palm_kg + 2 * (self.knuckle_kg + self.proximal_kg + self.distal_kg + 2 * self.pad_kg)


@dataclass(frozen=True)
class JointParams:
    """Passive mechanics per joint: bellow + hinge stiffness about the rest angle,
    viscous damping, limits (rad), and an added rotor-like inertia (see `armature`).
    ASSUMPTION: stiffness and damping are not in the paper. Stiffness is chosen with
    the moment arms so that the board's pressure range spans each joint's range (the
    slope k = A r / K_b of the paper's linear maps, Fig. 6); damping so that a step
    settles without ringing. Limits follow the paper's stated ranges."""
    rest_rad: dict = field(default_factory=lambda: {"root_lateral": 0.0, "root_flexion": math.radians(-10),
                                                     "tip": 0.0})
    stiffness_nm_per_rad: dict = field(default_factory=lambda: {"root_lateral": 2.06, "root_flexion": 1.23,
                                                                 "tip": 0.51})
    damping_nms_per_rad: dict = field(default_factory=lambda: {"root_lateral": 0.04, "root_flexion": 0.03,
                                                                "tip": 0.012})
    lower_rad: dict = field(default_factory=lambda: {"root_lateral": math.radians(-35),
                                                      "root_flexion": math.radians(-35), "tip": math.radians(-5)})
    upper_rad: dict = field(default_factory=lambda: {"root_lateral": math.radians(35),
                                                      "root_flexion": math.radians(95), "tip": math.radians(100)})
    # Isotropic inertia added to each moving finger link (kg m^2), like a rotor's
    # reflected inertia. The explicit torque law is unstable once sqrt(K/I)*dt exceeds
    # ~0.2; at 480 Hz this keeps every finger mode (air spring included) near 0.17.
    # Statics (forces, angles, compliance) do not depend on it; dynamics slow a little:
    # it is about four times the links' own inertia (see sim/world.py for the choice).
    armature_kgm2: float = 1e-4


@dataclass(frozen=True)
class PneumaticParams:
    supply_kpa: float = 200.0          # pressure tank, gauge (pump KVP8S keeps it up)
    vacuum_kpa: float = -55.0          # vacuum tank, gauge
    max_kpa: float = 120.0             # highest chamber reference (EVA bellow limit)
    min_kpa: float = -50.0             # lowest chamber reference
    atmosphere_kpa_abs: float = 101.325
    polytropic_n: float = 1.2          # ASSUMPTION: between isothermal (1.0) and adiabatic (1.4)
    # First-order flow lags through the valves at full opening, for a chamber of the
    # large bellow's volume (scaled by volume for the others); deflation is slower.
    # ASSUMPTION (the three below): chosen to match Fig. 8, "reaches the reference at
    # least once per cycle up to 5 Hz"; `experiment tracking` is therefore a calibrated
    # comparison (it finds 5.6 Hz tracked, 6.5 Hz missed), not a reproduction.
    inflate_tau_s: float = 0.025
    deflate_tau_s: float = 0.035
    dead_time_s: float = 0.004         # valve switching delay (two physics steps)
    # The board sizes each PWM duty to remove the fraction of the pressure error that
    # this closed-loop time constant asks for in one step, given what a fully open
    # valve can pass; large errors saturate at 100% (flow-limited).
    closed_loop_tau_s: float = 0.010   # ASSUMPTION: the board's loop; gain 0.19 per 480 Hz step, well damped
    sensor_noise_kpa: float = 0.3      # Honeywell SSC 60 psi: +/-0.25% FSS


@dataclass(frozen=True)
class GripperParams:
    geometry: GeometryParams = GeometryParams()
    mass: MassParams = MassParams()
    joints: JointParams = JointParams()
    pneumatics: PneumaticParams = PneumaticParams()
    pad_friction: float = 1.2          # ASSUMPTION: silicone on dry objects (typical 1-1.5; not measured)
    link_friction: float = 0.4         # ASSUMPTION: 3D-printed links
