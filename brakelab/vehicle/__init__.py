"""Vehicle data: the validated parameter schema (:mod:`.model`) and the bundled vehicles."""

from brakelab.vehicle.model import Vehicle

BUILTIN_VEHICLES = ("fenice",)

__all__ = ["Vehicle", "BUILTIN_VEHICLES"]
