"""skidsteer: energy and time costs for skid-steered wheeled robots.

Sub-packages: ``skidsteer.model`` (the chapter's physics), ``skidsteer.planner`` (OMPL and
CasADi adapters), ``skidsteer.scenarios`` (vehicles, terrains, maps as data files).
"""

__version__ = "0.1.0"
