"""What one simulated run does: the manoeuvre and its conditions (validated, units in names)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

Manoeuvre = Literal["ebs", "demand", "pedal", "coast"]
Strategy = Literal["friction", "parallel", "series", "one-pedal"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SurfaceChange(_Strict):
    """From ``from_x_m`` on (distance along the track from the start), the road is ``surface``."""

    from_x_m: float = Field(ge=0)
    surface: str


class ProfilePoint(_Strict):
    """A point of a piecewise-linear profile; ``t_s`` counts from the start of braking."""

    t_s: float = Field(ge=0)
    value: float


class Scenario(_Strict):
    manoeuvre: Manoeuvre = "ebs"
    initial_speed_kmh: float = Field(80.0, gt=0, le=130)
    surface: str = "dry"
    surface_changes: tuple[SurfaceChange, ...] = ()
    grade_pct: float = Field(0.0, ge=-30, le=30, description="uphill positive [%]")
    strategy: Strategy = "friction"
    abs: bool = False
    trigger_time_s: float = Field(0.5, ge=0, description="cruise time before the trigger / first brake [s]")
    max_duration_s: float = Field(60.0, gt=0, le=3600)
    hold_time_s: float = Field(1.0, ge=0, description="time simulated after standstill [s]")
    demand_profile: tuple[ProfilePoint, ...] = Field(
        (ProfilePoint(t_s=0.0, value=0.0), ProfilePoint(t_s=0.2, value=8.0)),
        description="demand manoeuvre: requested deceleration [m/s^2] against time from brake start",
    )
    pedal_profile: tuple[ProfilePoint, ...] = Field(
        (ProfilePoint(t_s=0.0, value=0.0), ProfilePoint(t_s=0.3, value=1.0)),
        description="pedal manoeuvre: pedal travel [0..1] against time from brake start",
    )
    circuit_failure: Literal["none", "front", "rear"] = "none"
    tractive_system_on: bool = True
    initial_disc_temperature_c: float | None = Field(None, ge=-40, le=900)
    initial_soc: float | None = Field(None, ge=0, le=1)
    payload_kg: float = Field(0.0, ge=-200, le=500, description="added to the vehicle mass (negative: no driver) [kg]")
    gnss: bool = False
    noise_scale: float = Field(1.0, ge=0, le=10)
    release_speed_kmh: float = Field(0.0, ge=0, description="brakes released below this speed; 0 = brake to standstill [km/h]")
    stops: int = Field(1, ge=1, le=500, description="repeated stops: brake to release speed, drive back up, cool down")
    cool_down_s: float = Field(10.0, ge=0, description="cruise time between repeated stops [s]")
    drive_accel_mps2: float = Field(3.0, gt=0, le=15, description="acceleration back to speed between stops [m/s^2]")

    @model_validator(mode="after")
    def _check(self) -> "Scenario":
        for name in ("demand_profile", "pedal_profile"):
            pts = getattr(self, name)
            if len(pts) < 1:
                raise ValueError(f"{name} needs at least one point")
            if any(b.t_s < a.t_s for a, b in zip(pts, pts[1:])):
                raise ValueError(f"{name}: t_s must not decrease")
        if any(p.value < 0 or p.value > 1 for p in self.pedal_profile):
            raise ValueError("pedal_profile values are pedal travel between 0 and 1")
        if any(p.value < 0 for p in self.demand_profile):
            raise ValueError("demand_profile values are decelerations, >= 0 [m/s^2]")
        if self.release_speed_kmh >= self.initial_speed_kmh:
            raise ValueError("release_speed_kmh must be below initial_speed_kmh")
        if self.stops > 1 and self.release_speed_kmh <= 0:
            raise ValueError("repeated stops need release_speed_kmh > 0")
        if any(b.from_x_m <= a.from_x_m for a, b in zip(self.surface_changes, self.surface_changes[1:])):
            raise ValueError("surface_changes must be in increasing from_x_m")
        return self
