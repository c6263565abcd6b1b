"""adaptive_rfpt: adaptive control of URDF robots with a modified Slotine-Li
controller and Robust Fixed Point Transformations, built on Pinocchio."""

__all__ = ["Robot", "RobotLoadError", "__version__", "available_robots", "load_robot"]


def __getattr__(name: str):
    # Imported when first asked for: the package itself imports nothing, so the
    # command line starts at once and a Ctrl-C during its start-up stays quiet
    # (the robot loader imports Pinocchio; the version reads the metadata).
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            value = version("adaptive_rfpt")
        except PackageNotFoundError:  # running from a source tree that is not installed
            value = "0.0.0+unknown"
        globals()["__version__"] = value
        return value
    if name in ("Robot", "RobotLoadError", "available_robots", "load_robot"):
        from . import robots

        return getattr(robots, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
