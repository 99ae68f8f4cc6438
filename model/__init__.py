"""The chapter's physics: kinematics, friction, dynamics, power, limits."""

from .errors import InputError
from .params import Parameter, Terrain, Vehicle, parameters_dict, terrain, vehicle
from .steady import SteadyState, steady_state, steady_state_wheels

__all__ = ["InputError", "Parameter", "Terrain", "Vehicle", "parameters_dict", "terrain", "vehicle", "SteadyState", "steady_state", "steady_state_wheels"]
