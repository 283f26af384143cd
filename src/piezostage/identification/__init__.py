"""System identification (thesis 3.2, 3.4).

FRF estimation (records and FRF files), transfer-function fitting with delay, time-domain
validation, Bouc-Wen and Prandtl-Ishlinskii hysteresis identification and their inverse
feedforward.
"""


from ._bouc_wen_id import (
    PLAY_BOUNDS,
    TABLE_3_1,
    BoucWenIdentification,
    identify_bouc_wen,
    simulate_bouc_wen_model,
    structure_from_transfer_function,
)
from ._delay import discrete_plant_delayed
from ._feedforward import FeedforwardComparison, compare_feedforward, hysteresis_feedforward
from ._frf import FrequencyResponse, estimate_frf, excitation_coverage, excited_band
from ._frf_file import read_frf, write_frf
from ._initial_state import VALIDATION_STATES, record_initial_state
from ._model_file import (
    INITIAL_STATES,
    BoucWenModel,
    PrandtlIshlinskiiModel,
    load_model,
    save_model,
)
from ._plant_model import PlantModel
from ._prandtl_ishlinskii_id import PrandtlIshlinskiiIdentification, identify_prandtl_ishlinskii
from ._tf_fit import (
    TransferFunctionFit,
    fit_orders,
    fit_transfer_function,
    frequency_weighting,
    select_order,
)
from ._validation import (
    ValidationResult,
    detect_step,
    min_validation_samples,
    simulate_model,
    validate_model,
)

__all__ = [
    "INITIAL_STATES",
    "PLAY_BOUNDS",
    "TABLE_3_1",
    "VALIDATION_STATES",
    "BoucWenIdentification",
    "BoucWenModel",
    "FeedforwardComparison",
    "FrequencyResponse",
    "PlantModel",
    "PrandtlIshlinskiiIdentification",
    "PrandtlIshlinskiiModel",
    "TransferFunctionFit",
    "ValidationResult",
    "compare_feedforward",
    "detect_step",
    "discrete_plant_delayed",
    "estimate_frf",
    "excitation_coverage",
    "excited_band",
    "fit_orders",
    "fit_transfer_function",
    "frequency_weighting",
    "hysteresis_feedforward",
    "identify_bouc_wen",
    "identify_prandtl_ishlinskii",
    "load_model",
    "min_validation_samples",
    "read_frf",
    "record_initial_state",
    "save_model",
    "select_order",
    "simulate_bouc_wen_model",
    "simulate_model",
    "structure_from_transfer_function",
    "validate_model",
    "write_frf",
]
