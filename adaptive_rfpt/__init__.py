"""adaptive_rfpt: adaptive control of URDF robots with a modified Slotine-Li
controller and Robust Fixed Point Transformations, built on Pinocchio."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("adaptive_rfpt")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

from .robots import Robot, RobotLoadError, available_robots, load_robot

__all__ = ["Robot", "RobotLoadError", "__version__", "available_robots", "load_robot"]
