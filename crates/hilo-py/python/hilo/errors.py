"""hilo's exceptions. Each carries the Rust error's text, which names the field, file or value
at fault."""


class HiloError(RuntimeError):
    """Base class of every error raised by hilo."""


class ConfigError(HiloError, ValueError):
    """A bad argument, config key, value or file."""


class ModelError(HiloError):
    """A robot model that cannot be built or loaded (URDF file, built-in name)."""


class SimulationError(HiloError):
    """The simulator rejected a command or diverged."""


class ControllerError(HiloError):
    """A controller that cannot be built for the model or settings."""


__all__ = ["HiloError", "ConfigError", "ModelError", "SimulationError", "ControllerError"]
