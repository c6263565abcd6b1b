"""adaptive_rfpt: adaptive control of URDF robots with a modified Slotine-Li
controller and Robust Fixed Point Transformations, built on Pinocchio."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("adaptive_rfpt")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["Robot", "RobotLoadError", "__version__", "available_robots", "load_robot"]


def __getattr__(name: str):
    # The robot loader imports Pinocchio: only when asked for (the command line
    # starts without it, and Ctrl-C during its start-up stays quiet).
    if name in ("Robot", "RobotLoadError", "available_robots", "load_robot"):
        from . import robots

        return getattr(robots, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
