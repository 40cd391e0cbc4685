"""brakelab: braking test tool for Formula Student electric driverless cars.

The package reads as the pipeline it implements:

vehicle data -> physics -> control -> simulation -> campaign -> io (logs) -> analysis -> report
"""

__version__ = "0.2.0"
