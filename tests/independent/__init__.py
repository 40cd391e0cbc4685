"""brakelab's independent test bench (issue 9): a second model of a braking car, a sensor-fault
matrix and writers of ROS 2 bags and brakelab logs. It shares no code with brakelab's simulator
or estimator (no import of brakelab.physics, .simulation or .analysis here; ``score`` alone calls
brakelab, through its public functions, to judge it).

    import sys; sys.path.insert(0, "tests")
    from independent import make_case, matrix, CaseSpec, FaultSpec
"""

from .bench import CASES, FAULTS, Case, make_case, matrix
from .faults import FaultSpec, Timing, apply_faults
from .model import CaseSpec, TyreCurve, simulate_case

__all__ = ["CASES", "FAULTS", "Case", "CaseSpec", "FaultSpec", "Timing", "TyreCurve", "apply_faults", "make_case",
           "matrix", "simulate_case"]
