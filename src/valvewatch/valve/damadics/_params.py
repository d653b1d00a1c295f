"""Parameters of the DAMADICS actuator model and of the three Lublin actuators.

The constants of :data:`A3` are those of the DABLib v1.22 Simulink library (its ``CoreAct``
block, tuned on actuator 3 of the Lublin sugar factory). :data:`A1` and :data:`A2` keep the
DABLib structure and positioner and take what differs from the actuator specification
(DAMADICS "Specification of actuators", Tables 2-4) and the process specification (valve
Kv of A1); where neither document gives a value the rule used is stated on the field.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from ..._errors import ParameterError, check_param
from ..._validation import is_finite_real as _finite

__all__ = ["A1", "A2", "A3", "ACTUATORS", "ActuatorParams", "get_actuator"]

#: Gravity, m/s^2 (DABLib's gain block).
GRAVITY = 9.81
#: Gas constant of air, J/(kg K).
R_AIR = 287.0


@dataclass(frozen=True)
class ActuatorParams:
    """One DAMADICS actuator: positioner, spring-and-diaphragm servomotor, valve, sensors.

    All quantities are in SI units unless the name says otherwise; pressures are gauge
    (relative to the atmosphere) except ``atmospheric_pa``. The stem position ``x`` runs
    from 0 (valve open: the actuators are fail-open) to 1 (closed), as in the Lublin data
    ("percent of valve closing").

    Parameters
    ----------
    name, tag : str
        Short name (``'A3'``) and plant loop tag (``'LC74_20'``).
    stroke_m : float
        Nominal rod travel, m (38.1 mm).
    diaphragm_area_m2 : float
        Effective diaphragm area ``Ae``, m^2.
    spring_n_per_m : float
        Spring plus diaphragm stiffness ``k``, N/m.
    spring_preload_m : float
        Initial spring compression ``x0``, m: the spring force is ``k (x + x0)``.
    moving_mass_kg : float
        Mass of rod, plug and diaphragm, kg.
    viscous_n_s_per_m : float
        Viscous friction coefficient, N s/m.
    hysteresis : float
        Nominal width of the friction dead band (hysteresis loop) as a fraction of the
        stroke (DABLib: 1 %).
    dead_volume_m3 : float
        Chamber volume at ``x = 0``, m^3.
    air_temperature_k : float
        Air temperature, K (fixes the initial air mass).
    polytropic_index : float
        Polytropic index of the chamber air (1: isothermal).
    air_flow_coefficient : float
        Air mass flow through the fully open E/P stage, kg/s per sqrt(Pa) of pressure
        difference.
    supply_pa : float
        Positioner supply pressure ``Pz``, Pa.
    min_supply_pa : float
        Below this supply pressure the positioner delivers no air, Pa.
    atmospheric_pa : float
        Atmospheric pressure, Pa (absolute).
    setpoint_filter_s : float
        Time constant of each of the two first-order lags filtering CV, s.
    positioner_gain : float
        Proportional gain of the positioner controller (per unit of stroke).
    positioner_period_s : float
        Update period of the positioner's digital controller, s.
    kv : float
        Valve flow coefficient at the fully open position, m^3/h.
    kv_exponent : float
        Exponent ``n`` of the equal-percentage characteristic ``Kvr = exp(-n x)``.
    plug_diameter_m : float
        Plug diameter, m (area for the vena-contracta force).
    bypass_kv : float
        Flow coefficient of the fully opened bypass valve, m^3/h.
    pressure_range_pa, temperature_range_degc, flow_range_t_per_h, chamber_range_pa : float
        Upper ends of the measuring ranges (the lower ends are 0) that normalise the measured
        P1', P2', T1', F', and Ps', Pz' to 0..1.
    """

    name: str = "A3"
    tag: str = "LC74_20"
    stroke_m: float = 0.0381
    diaphragm_area_m2: float = 0.029
    spring_n_per_m: float = 60892.0
    spring_preload_m: float = 0.009525
    moving_mass_kg: float = 2.0
    viscous_n_s_per_m: float = 1500.0
    hysteresis: float = 0.01
    dead_volume_m3: float = 0.0055
    air_temperature_k: float = 293.0
    polytropic_index: float = 1.0
    air_flow_coefficient: float = 2.5e-6
    supply_pa: float = 600000.0
    min_supply_pa: float = 120000.0
    atmospheric_pa: float = 101325.0
    setpoint_filter_s: float = 0.30
    positioner_gain: float = 100.0
    positioner_period_s: float = 0.035
    kv: float = 120.0
    kv_exponent: float = 5.0
    plug_diameter_m: float = 0.050
    bypass_kv: float = 19.75
    pressure_range_pa: float = 4.0e6
    temperature_range_degc: float = 200.0
    flow_range_t_per_h: float = 40.0
    chamber_range_pa: float = 1.0e6

    def __post_init__(self) -> None:
        o = "ActuatorParams"
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("name", "tag"):
                check_param(o, f.name, isinstance(v, str) and v != "", "a non-empty string", v)
                continue
            nonneg = f.name in ("hysteresis", "min_supply_pa", "bypass_kv")
            ok = _finite(v) and (v >= 0 if nonneg else v > 0)
            check_param(o, f.name, ok, "a non-negative number" if nonneg else "positive", v)
        h = self.hysteresis
        check_param(o, "hysteresis", h < 1, "a fraction of the stroke below 1", h)

    @property
    def bench_set_pa(self) -> tuple[float, float]:
        """Chamber pressures that start and end the stroke with the valve detached, Pa.

        ``(k x0 - m g) / Ae`` and ``(k (x0 + stroke) - m g) / Ae``: the force balance without
        flow forces (DABLib A3: 19.3 and 99.3 kPa, the standard 20..100 kPa bench set).
        """
        w = self.moving_mass_kg * GRAVITY
        lo = (self.spring_n_per_m * self.spring_preload_m - w) / self.diaphragm_area_m2
        hi = (
            self.spring_n_per_m * (self.spring_preload_m + self.stroke_m) - w
        ) / self.diaphragm_area_m2
        return lo, hi

    @property
    def initial_air_mass_kg(self) -> float:
        """Air in the vented chamber at ``x = 0``, kg."""
        return self.atmospheric_pa * self.dead_volume_m3 / (R_AIR * self.air_temperature_k)


def _servo(area_m2: float, bench_lo_pa: float, bench_hi_pa: float, stroke_m: float) -> dict:
    """Spring constant and preload from a bench set; mass, damping and volume scaled by area.

    DABLib's A3 values satisfy ``k = Ae (100 - 20 kPa) / stroke`` and ``x0 = 25 %`` of the
    stroke exactly; the moving mass, viscous coefficient and dead volume are scaled with the
    diaphragm area, which keeps the mechanical time constants and the chamber depth of A3.
    """
    k = area_m2 * (bench_hi_pa - bench_lo_pa) / stroke_m
    scale = area_m2 / 0.029
    return {
        "diaphragm_area_m2": area_m2,
        "spring_n_per_m": k,
        "spring_preload_m": area_m2 * bench_lo_pa / k,
        "moving_mass_kg": 2.0 * scale,
        "viscous_n_s_per_m": 1500.0 * scale,
        "dead_volume_m3": 0.0055 * scale,
    }


#: Actuator 3, LC74_20, boiler-drum water level: the DABLib constants as they are.
A3 = ActuatorParams()

#: Actuator 1, LC51_03, thin-juice inflow to the first evaporator: POLNA 37-18 servomotor
#: (1290 cm^2, bench set 20..100 kPa, supply 140 kPa), DN200 valve with Kv 550 (process
#: specification, Table 1), plug diameter = DN, measuring ranges of the Lublin columns
#: (P 0..1000 kPa, T ..150 degC, F 0..500).
A1 = ActuatorParams(
    name="A1",
    tag="LC51_03",
    **_servo(0.129, 20e3, 100e3, 0.0381),
    supply_pa=140e3,
    kv=550.0,
    plug_diameter_m=0.200,
    pressure_range_pa=1.0e6,
    temperature_range_degc=150.0,
    flow_range_t_per_h=500.0,
)

#: Actuator 2, FC57_03, thick-juice outflow from the fifth evaporator stage: the same
#: servomotor as A1, DN100 valve. Its Kv is not documented; it is taken so that the
#: specified flow range (0..80 t/h) is the fully open flow at A1's design drop (50 kPa,
#: 986 kg/m^3), as A1's Kv 550 makes its own 400 t/h: 80 / (100 sqrt(0.05 / 986)) = 112.3.
#: Ranges of the Lublin columns (P 0..1000 kPa, T 0..150 degC, F 0..100).
A2 = ActuatorParams(
    name="A2",
    tag="FC57_03",
    **_servo(0.129, 20e3, 100e3, 0.0381),
    supply_pa=140e3,
    kv=112.3,
    plug_diameter_m=0.100,
    pressure_range_pa=1.0e6,
    temperature_range_degc=150.0,
    flow_range_t_per_h=100.0,
)

#: The three Lublin actuators by short name.
ACTUATORS: dict[str, ActuatorParams] = {"A1": A1, "A2": A2, "A3": A3}


def get_actuator(actuator: str | ActuatorParams) -> ActuatorParams:
    """Return the parameters for ``'A1'``, ``'A2'``, ``'A3'`` (or their tags), or ``actuator``.

    Examples
    --------
    >>> get_actuator("LC74_20").name
    'A3'
    """
    if isinstance(actuator, ActuatorParams):
        return actuator
    if isinstance(actuator, str):
        key = actuator.strip()
        for p in ACTUATORS.values():
            if key.upper() in (p.name.upper(), p.tag.upper(), f"DAMADICS-{p.name}".upper()):
                return p
    raise ParameterError(
        parameter="actuator",
        expected="one of 'A1', 'A2', 'A3' (or LC51_03, FC57_03, LC74_20) or an ActuatorParams",
        given=actuator,
    )
