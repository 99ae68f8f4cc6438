"""The chapter's physics, and the measurement tools built on it.

The names below are the public API of ``skidsteer.model``; each is imported on first use
(``import skidsteer.model`` loads no NumPy). The modules stay importable on their own
(``skidsteer.model.power``, ...). Two functions are not re-exported here because a module
of the same name exists: use ``skidsteer.simulate`` / ``skidsteer.diagnose`` (or
``skidsteer.model.simulate.simulate``, ``skidsteer.model.measurement.diagnose.diagnose``).

Vehicles and terrains
    :func:`vehicle`, :func:`terrain` (embedded by name, or a TOML file), :func:`load_vehicle`,
    :func:`load_terrain`, :class:`Vehicle`, :class:`Terrain`, :class:`Parameter`,
    :func:`parameters_dict`, :func:`with_values`.
Steady state and power
    :func:`steady_state`, :func:`steady_state_wheels`, :func:`turn_in_place`,
    :class:`SteadyState`, :class:`MotorState`, :func:`motor_state`, :func:`current`,
    :func:`voltage`, :func:`back_emf`, :func:`mechanical_power`, :func:`electrical_power`,
    :func:`motor_power`, :func:`sigma`, :func:`drawn_power`, :func:`total_power`,
    :func:`check_limits`, :class:`Violation`, :func:`inverse_dynamics`.
Effects
    :class:`EffectBase`, :func:`param`, :class:`StepContext`, :func:`has_hook`,
    :func:`library`, :func:`candidates`, :func:`load_effects_file`.
Logs, fits and parameter files
    :func:`read_log`, :func:`read_logs`, :class:`MeasurementLog`, :func:`compare_log`,
    :class:`LogComparison`, :func:`fit_logs`, :class:`LogFitResult`, :func:`split_holdout`,
    :func:`fit`, :class:`FitResult`, :func:`load_params_file`, :func:`apply_params_file`,
    :func:`read_params_effects`, :func:`write_params_file`, :class:`DiagnoseResult`,
    :class:`SimResult`, :func:`program`, :func:`random_program`, :class:`Program`.
Errors and statuses
    :class:`SkidsteerError`, :class:`InputError`, :class:`SolverError`, and the status enums
    :class:`FitStatus`, :class:`SimStatus`, :class:`PlanStatus`, :class:`ProfileStatus`,
    :class:`Verdict`, :class:`CoverageStatus`, :class:`IntervalStatus`,
    :class:`DesignStatus`, :class:`CheckStatus`, :class:`IdentStatus`, :class:`SanityStatus`.
"""

from ._lazy import lazy_exports

_EXPORTS = {
    **dict.fromkeys(["SkidsteerError", "InputError", "SolverError"], ".errors"),
    **dict.fromkeys(["FitStatus", "SimStatus", "PlanStatus", "ProfileStatus", "Verdict", "CoverageStatus", "IntervalStatus",
                     "DesignStatus", "CheckStatus", "IdentStatus", "SanityStatus"], ".status"),
    **dict.fromkeys(["Parameter"], ".parameter"),
    **dict.fromkeys(["Vehicle", "Terrain", "vehicle", "terrain", "load_vehicle", "load_terrain", "parameters_dict",
                     "with_values"], ".params"),
    **dict.fromkeys(["load_params_file", "apply_params_file", "read_params_effects", "write_params_file"], ".params_file"),
    **dict.fromkeys(["SteadyState", "steady_state", "steady_state_wheels", "turn_in_place"], ".steady"),
    **dict.fromkeys(["MotorState", "motor_state", "current", "voltage", "back_emf", "mechanical_power", "electrical_power",
                     "motor_power", "sigma", "drawn_power", "total_power"], ".power"),
    **dict.fromkeys(["check_limits", "Violation"], ".limits"),
    **dict.fromkeys(["inverse_dynamics"], ".dynamics"),
    **dict.fromkeys(["EffectBase", "StepContext", "has_hook", "param"], ".effect_api"),
    **dict.fromkeys(["library", "candidates", "load_effects_file"], ".effects"),
    **dict.fromkeys(["read_log", "read_logs", "MeasurementLog"], ".measurement.logs"),
    **dict.fromkeys(["compare_log", "LogComparison"], ".measurement.compare"),
    **dict.fromkeys(["fit_logs", "LogFitResult", "split_holdout"], ".measurement.logfit"),
    **dict.fromkeys(["fit", "FitResult"], ".measurement.fitting"),
    **dict.fromkeys(["DiagnoseResult"], ".measurement.diagnose_report"),
    **dict.fromkeys(["SimResult"], ".simulate"),
    **dict.fromkeys(["program", "random_program", "Program"], ".programs"),
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
