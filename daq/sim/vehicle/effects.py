"""Optional effects of a real car that the paper's model does not contain, switched on by name.

Each effect changes one thing the ECU or the gearbox does while the engine is cold,
and shows up in recorded signals the way it would on a real car (LambdaAct, the
alternator current, TCU_TccState, engine speed at idle, the gearbox oil's temperature), so the
residual loop has something physical to find; ``exhaust_heater`` and ``post_injection`` show in
none (the loop's library has no candidate for either, on purpose), so the loop has something it
must not explain away.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from coldphase.errors import BadInputError
from daq.sim.params import EngineParams


@dataclass
class EffectContext:
    """What an effect may look at, each simulation step."""

    t_since_key_on_s: float
    coolant_degc: float
    oil_degc: float
    trans_oil_degc: float
    coolant_at_key_on_degc: float
    ambient_degc: float


class Effect:
    """No-op defaults; an effect overrides the hooks it acts through."""

    name = ""
    description = ""

    def idle_raise_rpm(self, ctx: EffectContext) -> float:
        return 0.0

    def lambda_target(self, ctx: EffectContext) -> float:
        return 1.0

    def extra_alternator_current_a(self, ctx: EffectContext) -> float:
        return 0.0

    def lockup_inhibited(self, ctx: EffectContext) -> bool:
        return False

    def hidden_crank_load_w(self, ctx: EffectContext) -> float:
        return 0.0

    def gearbox_drag_nm(self, ctx: EffectContext) -> float:
        return 0.0

    def post_injection_fraction(self, ctx: EffectContext) -> float:
        return 0.0


def _ramp(value: float, zero_at: float, full_at: float) -> float:
    """0 at ``zero_at``, 1 at ``full_at``, clipped."""
    return min(max((value - zero_at) / (full_at - zero_at), 0.0), 1.0)


class ColdEnrichment(Effect):
    name = "cold_enrichment"
    description = "lambda below 1 while the coolant is cold (wall film on cold ports and liners)"

    def __init__(self, depth: float = 0.10) -> None:
        self.depth = depth  # the ECU's ColdEnrichFactor

    def lambda_target(self, ctx: EffectContext) -> float:
        return 1.0 - self.depth * _ramp(ctx.coolant_degc, 52.0, 25.0)


class AlternatorRecharge(Effect):
    name = "alternator_recharge"
    description = "the alternator recharges what the (cold) crank took from the battery"

    def extra_alternator_current_a(self, ctx: EffectContext) -> float:
        initial_a = 8.0 + 1.1 * max(0.0, 60.0 - ctx.coolant_at_key_on_degc)
        return initial_a * math.exp(-ctx.t_since_key_on_s / 170.0)


class TccInhibit(Effect):
    name = "tcc_inhibit"
    description = "torque-converter lock-up inhibited while the gearbox oil is cold"

    def lockup_inhibited(self, ctx: EffectContext) -> bool:
        return ctx.trans_oil_degc < 42.0


class RaisedIdle(Effect):
    name = "raised_idle"
    description = "idle speed raised while the coolant is cold (catalyst heating, smooth running)"

    def __init__(self, raise_rpm: float = 380.0) -> None:
        self.raise_rpm = raise_rpm  # the ECU's IdleRaiseCold

    def idle_raise_rpm(self, ctx: EffectContext) -> float:
        return self.raise_rpm * _ramp(ctx.coolant_degc, 58.0, 30.0)


class ExhaustHeater(Effect):
    """Outside the residual loop's library on purpose: its load shows in no recorded signal."""

    name = "exhaust_heater"
    description = ("electrically heated catalyst on a 48 V belt generator for the first minute after a cold start: "
                   "a crank load that neither the 12 V alternator current nor any other recorded signal shows")
    heater_w, generator_efficiency, on_s, ramp_s, max_key_on_coolant_degc = 2000.0, 0.8, 60.0, 10.0, 40.0

    def hidden_crank_load_w(self, ctx: EffectContext) -> float:
        if ctx.coolant_at_key_on_degc > self.max_key_on_coolant_degc:
            return 0.0
        on = _ramp(ctx.t_since_key_on_s, self.on_s, self.on_s - self.ramp_s)
        return self.heater_w / self.generator_efficiency * on


def atf_viscosity_mm2_s(t_degc: float) -> float:
    """The simulated gearbox's ATF (34 mm2/s at 40 degC, 7.0 at 100 degC), ASTM D341 through those two points:
    a fluid of the simulator's own, so the loop's candidate (its own Dexron-VI-class fluid) is not the truth."""
    t_k = min(max(t_degc, -40.0), 150.0) + 273.15
    return 10.0 ** (10.0 ** (_WALTHER_A - _WALTHER_B * math.log10(t_k))) - 0.7


def _walther(nu40: float, nu100: float) -> tuple[float, float]:
    z40, z100 = (math.log10(math.log10(nu + 0.7)) for nu in (nu40, nu100))
    b = (z40 - z100) / (math.log10(373.15) - math.log10(313.15))
    return z40 + b * math.log10(313.15), b


_WALTHER_A, _WALTHER_B = _walther(34.0, 7.0)


class GearboxOilDrag(Effect):
    name = "gearbox_oil_drag"
    description = "the gearbox's spin loss (churning, open clutches) grows with the cold ATF's viscosity"

    def __init__(self, warm_nm: float = 2.5, exponent: float = 0.6) -> None:
        self.warm_nm, self.exponent = warm_nm, exponent

    def gearbox_drag_nm(self, ctx: EffectContext) -> float:
        """Drag at the gearbox input, carried by the crank: warm_nm at 80 degC ATF, times (nu / nu_80)^exponent."""
        return self.warm_nm * (atf_viscosity_mm2_s(ctx.trans_oil_degc) / atf_viscosity_mm2_s(80.0)) ** self.exponent


class PostInjection(Effect):
    """Outside the residual loop's library on purpose: no recorded signal shows the late injection."""

    name = "post_injection"
    description = ("a late injection after the main one while the catalyst heats after a cold start: fuel the "
                   "injectors (and InjFuelMassFlow) count, burned in the exhaust, no torque, no signal of its own")
    max_key_on_coolant_degc, ramp_s = 40.0, 10.0

    def __init__(self, fraction: float = 0.05, on_s: float = 90.0) -> None:
        self.fraction, self.on_s = fraction, on_s

    def post_injection_fraction(self, ctx: EffectContext) -> float:
        if ctx.coolant_at_key_on_degc > self.max_key_on_coolant_degc:
            return 0.0
        return self.fraction * _ramp(ctx.t_since_key_on_s, self.on_s, self.on_s - self.ramp_s)


EFFECTS: dict[str, type[Effect]] = {
    cls.name: cls for cls in (ColdEnrichment, AlternatorRecharge, TccInhibit, RaisedIdle, GearboxOilDrag,
                              ExhaustHeater, PostInjection)
}


def make_effects(names: list[str] | tuple[str, ...], engine: EngineParams | None = None) -> list[Effect]:
    """The effects named, in that order, with the amplitudes the ECU's calibration gives (``engine``);
    an unknown name is the user's one-line error."""
    unknown = [n for n in names if n not in EFFECTS]
    if unknown:
        raise BadInputError(f"unknown effect {unknown[0]!r}; known: {', '.join(sorted(EFFECTS))}")
    engine = engine or EngineParams()
    calibrated = {RaisedIdle.name: lambda: RaisedIdle(engine.idle_raise_cold_rpm),
                  ColdEnrichment.name: lambda: ColdEnrichment(engine.cold_enrich_factor),
                  GearboxOilDrag.name: lambda: GearboxOilDrag(engine.gearbox_drag_warm_nm,
                                                              engine.gearbox_drag_exponent),
                  PostInjection.name: lambda: PostInjection(engine.post_injection_fraction, engine.post_injection_s)}
    return [calibrated[n]() if n in calibrated else EFFECTS[n]() for n in names]


@dataclass(slots=True)
class Demands:
    """What the effects switched on ask of the engine and gearbox in one step, all together."""

    idle_rpm: float
    lambda_target: float
    alternator_extra_a: float
    hidden_crank_w: float  # a crank load no recorded signal shows (ExhaustHeater)
    lockup_inhibited: bool
    gearbox_drag_nm: float = 0.0  # the gearbox's spin loss at its input (GearboxOilDrag)
    post_injection_fraction: float = 0.0  # of the main fuel, burned in the exhaust (PostInjection)


def demands(effects: list[Effect], ctx: EffectContext, base_idle_rpm: float) -> Demands:
    """Every effect at once: idle raises, currents and loads add up, the richest lambda wins, any one
    inhibits lock-up."""
    return Demands(
        idle_rpm=base_idle_rpm + sum(e.idle_raise_rpm(ctx) for e in effects),
        lambda_target=min(e.lambda_target(ctx) for e in effects) if effects else 1.0,
        alternator_extra_a=sum(e.extra_alternator_current_a(ctx) for e in effects),
        hidden_crank_w=sum(e.hidden_crank_load_w(ctx) for e in effects),
        lockup_inhibited=any(e.lockup_inhibited(ctx) for e in effects),
        gearbox_drag_nm=sum(e.gearbox_drag_nm(ctx) for e in effects),
        post_injection_fraction=sum(e.post_injection_fraction(ctx) for e in effects),
    )
