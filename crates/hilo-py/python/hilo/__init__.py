"""hilo from Python.

Every task registered in hilo (``hilo.tasks()``) as a Gymnasium environment, stepped by hilo's
Rust simulator and controllers:

    >>> import gymnasium as gym, hilo
    >>> env = gym.make("hilo/cajun-v0")                       # one environment
    >>> envs = hilo.make_vec("cajun", num_envs=1024)          # a gymnasium VectorEnv
    >>> envs = gym.make_vec("hilo/cajun-v0", num_envs=1024, vectorization_mode="vector_entry_point")

Run configs are hilo's (``hilo config TASK`` on the command line, ``hilo.task_config(TASK)``
here); override keys with ``sets=["task.gait=bound"]``. Errors are the classes of
``hilo.errors`` and carry the Rust message, which names the key, file or value at fault.
"""

from . import _hilo
from ._hilo import LocomotionController, Model, VecEnv, World, task_config, tasks
from .envs import HiloEnv, HiloVectorEnv, make, make_vec, register_envs
from .errors import ConfigError, ControllerError, HiloError, ModelError, SimulationError

__version__ = _hilo.__version__

register_envs()

__all__ = [
    "VecEnv",
    "Model",
    "World",
    "LocomotionController",
    "HiloEnv",
    "HiloVectorEnv",
    "make",
    "make_vec",
    "tasks",
    "task_config",
    "register_envs",
    "HiloError",
    "ConfigError",
    "ModelError",
    "SimulationError",
    "ControllerError",
]
