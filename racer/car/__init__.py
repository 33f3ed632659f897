"""Cars: dynamics, ray sensors, crash against walls; vectorized over N cars."""

from racer.car.params import CAR_RADIUS, CHECKPOINT_RADIUS, OBS_SIZE, RAY_ENDS, CarParams

__all__ = ["CAR_RADIUS", "CHECKPOINT_RADIUS", "OBS_SIZE", "RAY_ENDS", "CarParams"]
