"""The pneumatic control board (paper §III-A-c, Fig. 3(h)-(i)) and its chambers.

Supply: two pumps keep a pressure tank and a vacuum tank at constant pressure (the
pumps are assumed to keep up). Each chamber has an inflate and an exhaust solenoid
valve, driven by PWM. While regulating, exhaust goes to the vacuum tank: the duty is
sized to the room towards that sink, so it lands on references above atmospheric as
well, and a bellow deflates as fast as it inflates instead of stalling near 0 kPa.
Vent opens the exhaust to the atmosphere. A closed loop runs every physics step (480 Hz) on
noisy pressure-sensor readings: each PWM duty is the pressure change wanted this step
(the error times 1 - exp(-dt / closed_loop_tau)) over the change a fully open valve
would give, saturated at 100%. Valve commands take effect after the dead time.

Chamber dynamics, in absolute pressure:
- flow through an open valve is a first-order lag towards the source (or sink)
  pressure with time constant tau / duty, scaled by the chamber's nominal volume
  (bigger chambers fill slower; the +/-20% change of volume with bellow extension is
  left out of the fill rate, not of the air spring below); inflation and deflation
  have separate tau;
- the trapped air follows p V^n = const when the chamber volume changes, which
  makes a closed chamber an air spring (Holding mode);
both updated exactly over a step (exponential / power law), so they are stable.
"""
from __future__ import annotations

from enum import IntEnum

import numpy as np

from app.gripper.params import PneumaticParams


class ValveMode(IntEnum):
    REGULATE = 0   # closed-loop pressure control towards the reference
    HOLD = 1       # both valves shut: the air is trapped
    VENT = 2       # exhaust open to the atmosphere, controller off


class ControlBoard:
    """The chambers of the grippers and the board that regulates them.

    `step()` runs every physics step (~10^5 times a trial) and numpy's per-call
    overhead, not arithmetic, is its cost: whatever only changes with a command
    (masks, exhaust sinks) is worked out when the command arrives.
    """

    def __init__(self, params: PneumaticParams, nominal_volumes_m3: np.ndarray, reference_volume_m3: float,
                 dt: float, rng: np.random.Generator):
        self.params = params
        self.dt = dt
        self.rng = rng
        n = len(nominal_volumes_m3)
        self.atm = params.atmosphere_kpa_abs
        self.pressure_abs = np.full(n, self.atm)      # true chamber pressure, kPa abs
        self.reference_kpa = np.zeros(n)              # commanded, gauge
        self._reference_abs = np.full(n, self.atm)    # commanded, abs
        self.mode = np.full(n, ValveMode.VENT, dtype=np.int8)
        self.measured_kpa = np.zeros(n)
        self._volume: np.ndarray | None = None
        scale = reference_volume_m3 / np.asarray(nominal_volumes_m3)
        # Log of the pressure gap a fully open valve leaves after one step.
        self._log_keep_in = -scale * dt / params.inflate_tau_s
        self._log_keep_out = -scale * dt / params.deflate_tau_s
        self._full_in = -np.expm1(self._log_keep_in)
        self._full_out = -np.expm1(self._log_keep_out)
        self._loop_gain = 1 - np.exp(-dt / params.closed_loop_tau_s)
        self._supply_abs = self.atm + params.supply_kpa
        self._update_masks()
        delay = max(0, int(round(params.dead_time_s / dt)))
        idle = (np.zeros(n), np.zeros(n), np.full(n, self.atm))
        self._pipeline = [idle] * delay  # valve commands on their way to the valves

    @property
    def pressure_kpa(self) -> np.ndarray:
        """True gauge pressures (what the physics feels)."""
        return self.pressure_abs - self.atm

    def set_reference(self, reference_kpa, mode: ValveMode = ValveMode.REGULATE, chambers=None) -> None:
        p = self.params
        idx = slice(None) if chambers is None else chambers
        self.reference_kpa[idx] = np.clip(reference_kpa, p.min_kpa, p.max_kpa)
        self._reference_abs[idx] = self.reference_kpa[idx] + self.atm
        self.mode[idx] = mode
        self._update_masks()

    def hold(self, chambers=None) -> None:
        """Shut both valves; on leaving Holding, regulation starts from the trapped pressure."""
        idx = slice(None) if chambers is None else chambers
        self.mode[idx] = ValveMode.HOLD
        self._reference_abs[idx] = self.pressure_abs[idx]
        self.reference_kpa[idx] = self.pressure_abs[idx] - self.atm
        self._update_masks()

    def _update_masks(self) -> None:
        self._regulate = (self.mode == ValveMode.REGULATE).astype(float)
        self._vent = (self.mode == ValveMode.VENT).astype(float)
        regulating = self.mode == ValveMode.REGULATE
        self._sink_abs = np.where(regulating, self.atm + self.params.vacuum_kpa, self.atm)

    def step(self, volumes_m3: np.ndarray) -> np.ndarray:
        """Advance one physics step given the chamber volumes now; returns gauge kPa."""
        pa = self.pressure_abs
        if self._volume is not None:  # trapped air follows the volume change: p V^n const
            pa *= (self._volume / volumes_m3) ** self.params.polytropic_n
        self._volume = volumes_m3
        self._pipeline.append(self._controller())
        inflate, exhaust, sink = self._pipeline.pop(0)  # what has come through the dead time
        pa -= (self._supply_abs - pa) * np.expm1(inflate * self._log_keep_in)
        pa -= (sink - pa) * np.expm1(exhaust * self._log_keep_out)
        return pa - self.atm

    def _controller(self):
        """PWM duties (inflate, exhaust) and the exhaust sink of every chamber, from sensors."""
        measured = self.pressure_abs + self.rng.normal(0.0, self.params.sensor_noise_kpa, self.pressure_abs.shape)
        self.measured_kpa = measured - self.atm
        wanted = (self._reference_abs - measured) * self._loop_gain
        up = wanted > 0
        # The change a fully open valve would make this step, towards supply or sink.
        room = np.where(up, (self._supply_abs - measured) * self._full_in, (measured - self._sink_abs) * self._full_out)
        duty = np.minimum(np.maximum(wanted / (room + 1e-6), -1.0), 1.0) * self._regulate
        return np.maximum(duty, 0.0), np.maximum(-duty, 0.0) + self._vent, self._sink_abs
