"""Equal-budget tuning (``lrsm tune CONFIG``): every technique gets the same number of evaluations
over its declared knob space on the tuning scenes; the chosen configurations are then evaluated on
held-out scenes next to the defaults (and built-in presets such as the LRSM's ``paper``)."""
from .config import TuneConfig, load_tune_config, parse_tune_config
from .protocol import TuneResult, run_tuning
from .space import KnobSpace, build_space

__all__ = ["TuneConfig", "load_tune_config", "parse_tune_config", "KnobSpace", "build_space",
           "TuneResult", "run_tuning"]
