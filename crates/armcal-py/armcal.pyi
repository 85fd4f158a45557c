"""armcal: design of experiments and calibration for robot arms.

Angles are in degrees and lengths in the robot file's unit, everywhere. Results are
dicts with the keys of the matching CLI command's ``--json`` document
(docs/formats.md); their numeric arrays are float64 numpy arrays.
"""

from os import PathLike
from typing import Any, Callable, Literal, Mapping, Optional, Sequence, Tuple, TypedDict, Union, final, type_check_only

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "__version__",
    "Arm",
    "InputError",
    "UnusableResultError",
    "plan",
    "evaluate",
    "synth",
    "identify",
    "simulate",
    "compensate",
    "information",
    "estimable",
    "to_json",
    "save_errors",
    "load_errors",
    "_restore_arm",
]

_Path = Union[str, "PathLike[str]"]
_Array = npt.ArrayLike
_Errors = Union[Mapping[str, Any], _Path]
_Result = dict[str, Any]
_F64 = npt.NDArray[np.float64]
_Progress = Callable[[int, int], object]

@type_check_only
class PlanResult(TypedDict):
    """The ``plan --json`` document (docs/formats.md): the same keys for every robot, None where a key does not apply."""
    certificate: Optional[Any]
    certified_lower_bound: Optional[Any]
    chosen_m: Optional[Any]
    criterion: str
    d_efficiency: Optional[float]
    distinct: int
    efficiency_bound: Optional[Any]
    efficiency_bound_kind: Optional[Any]
    efficiency_one_possible: Optional[bool]
    fallbacks: list[Any]
    inside_region: bool
    limitations: list[Any]
    m: int
    max_abs_q_deg: float
    method: str
    model: Literal["planar", "spatial"]
    n: int
    p: int
    payloads: Optional[_F64]
    poses: _F64
    predicted: dict[str, Any]

@type_check_only
class EvaluateResult(TypedDict):
    """The ``evaluate --json`` document (docs/formats.md): the same keys for every robot, None where a key does not apply."""
    condition_number: float
    d_efficiency: float
    det_c: Optional[float]
    det_d: Optional[float]
    det_s: Optional[float]
    efficiency_bound: Optional[float]
    efficiency_bound_kind: Optional[str]
    identifiable: bool
    log_det: float
    m: int
    max_offdiag: Optional[float]
    model: Literal["planar", "spatial"]
    n: int
    observability: dict[str, Any]
    p: int
    predicted: dict[str, Any]
    rank: int
    reason: Optional[Any]
    test_poses: Optional[Any]

@type_check_only
class ParameterRow(TypedDict):
    """One identified parameter of ``identify``: estimate, standard error (posterior
    under a ``[prior]``), unit and 95 % interval."""
    name: str
    estimate: float
    std: Optional[float]
    unit: str
    lower: Optional[float]
    upper: Optional[float]
    prior: bool

@type_check_only
class FixedRow(TypedDict):
    """A parameter held at zero: by the rank (absorbed into others) or by ``fixed``."""
    name: str
    absorbed_into: list[str]
    coefficients: _F64 | list[float]
    held_by: Literal["rank", "fixed"]

@type_check_only
class WarningRow(TypedDict):
    kind: str
    message: str

@type_check_only
class IdentifyResult(TypedDict):
    """The ``identify --json`` document (docs/formats.md): the same keys for every robot, None where a key does not apply."""
    base: Optional[Any]
    base_std: Optional[Any]
    condition_number: float
    converged: bool
    covariance: Optional[_F64]
    dl: Optional[_F64]
    dl_std: Optional[_F64]
    dq: Optional[_F64]
    dq_std: Optional[_F64]
    dtheta: Optional[_F64]
    dtheta_std: Optional[_F64]
    fixed: list[FixedRow]
    iterations: int
    m: int
    max_angle_residual: Optional[Any]
    max_residual: float
    method: str
    model: Literal["planar", "spatial"]
    n: int
    nominal_rms_residual: float
    parameters: list[ParameterRow]
    rms_residual: float
    robust: Optional[Any]
    sigma_hat: Optional[float]
    sigma_scale: Optional[float]
    validation: Optional[Any]
    warnings: list[WarningRow]

@type_check_only
class SimulateResult(TypedDict):
    """The ``simulate --json`` document (docs/formats.md): the same keys for every robot, None where a key does not apply."""
    base_std: Optional[Any]
    dl_bias: Optional[_F64]
    dl_std: Optional[_F64]
    dq_bias: Optional[_F64]
    dq_std: Optional[_F64]
    dtheta_bias: Optional[_F64]
    dtheta_std: Optional[_F64]
    failed: int
    m: int
    mean_iterations: Optional[float]
    method: str
    model: Literal["planar", "spatial"]
    n: int
    noise: dict[str, Any]
    not_converged: int
    parameters: list[Any]
    predicted: dict[str, Any]
    seed: int
    sigma: float
    trials: int

@type_check_only
class CompensateResult(TypedDict):
    """The ``compensate --json`` document (docs/formats.md): the same keys for every robot, None where a key does not apply."""
    commands: list[Any]
    k: int
    model: Literal["planar", "spatial"]
    n: int
    q: _F64
    targets: int
    unreachable: int


class InputError(ValueError):
    """Bad input: a file, an array or an argument is wrong (the CLI exits 2)."""

class UnusableResultError(RuntimeError):
    """The input was valid but the result is not usable (the CLI exits 1)."""

    result: Optional["CompensateResult"]
    """For ``compensate``: the whole result, with the unreachable targets; None otherwise."""

@final
class Arm:
    """A robot arm, one type for every kind: a planar n-link arm (nominal link lengths,
    joint limits in degrees, base offset, measurement sigma in the length unit, the
    region the measuring device sees) or, from a robot file with ``urdf``, a spatial
    serial arm (``model == "spatial"``). Every function takes any arm."""

    def __new__(
        cls,
        *,
        lengths: Sequence[float],
        joint_min: Optional[Sequence[float]] = None,
        joint_max: Optional[Sequence[float]] = None,
        base_offset: bool = False,
        sigma: Optional[float] = None,
        name: Optional[str] = None,
        region: Optional[Mapping[str, Sequence[float]]] = None,
    ) -> "Arm": ...
    @staticmethod
    def from_toml(path: _Path) -> "Arm":
        """Reads a robot file (TOML): planar, or spatial with ``urdf`` (planar when the
        chain's joints turn about parallel axes; its arrays then hold the URDF's joint
        readings, x and y in the plane of motion, and offsets of the readings)."""
    @property
    def model(self) -> Literal["planar", "spatial"]: ...
    @property
    def kind(self) -> Literal["planar", "spatial"]:
        """The same as ``model``."""
    @property
    def n(self) -> int:
        """Number of links (joints)."""
    @property
    def name(self) -> Optional[str]: ...
    @property
    def lengths(self) -> Optional[list[float]]:
        """A planar arm's nominal link lengths (length unit); None for a spatial arm."""
    @property
    def joint_min(self) -> Optional[list[float]]:
        """Lower joint limits (degrees), None when a planar arm's joints are unrestricted."""
    @property
    def joint_max(self) -> Optional[list[float]]:
        """Upper joint limits (degrees), None when a planar arm's joints are unrestricted."""
    @property
    def base_offset(self) -> bool: ...
    @property
    def sigma(self) -> Optional[float]:
        """Measurement sigma in force (length unit)."""
    @property
    def unit(self) -> Optional[Literal["mm", "m"]]:
        """The files' length unit, None when a planar robot file states none."""
    @property
    def joint_names(self) -> list[str]:
        """The URDF's joint names, else q1..qn."""
    @property
    def markers(self) -> Optional[list[list[float]]]:
        """A spatial arm's markers in the tip frame (length unit); None otherwise."""
    @property
    def region(self) -> Optional[dict[str, list[float]]]: ...
    @property
    def parameter_names(self) -> list[str]:
        """Names of the parameters results report, in their order."""
    @property
    def parameters(self) -> list[str]:
        """The same as ``parameter_names``."""
    def fk(self, q: _Array, errors: Optional[_Errors] = None) -> _F64:
        """What the device measures at readings q ((k, n) degrees, or one pose): (k, d)
        observation columns, bit for bit noise-free ``synth``."""
    def jacobian(self, q: _Array, errors: Optional[_Errors] = None) -> _F64:
        """(k·d, p): ∂fk/∂parameter, columns in ``parameter_names`` order, per degree for
        an angle (roll, pitch, yaw rows in degrees)."""

def plan(
    arm: Arm,
    m: Optional[int] = None,
    *,
    points: Optional[int] = None,
    method: Literal["auto", "fourier", "two-level", "optimize", "random"] = "auto",
    criterion: Literal["d", "a", "e", "g", "test"] = "d",
    seed: Optional[int] = None,  # None: 1
    starts: Optional[int] = None,  # None: 10
    target_dl_std: Optional[float] = None,
    target_dtheta_std: Optional[float] = None,
    sigma: Optional[float] = None,
    test_poses: Optional[Union[_Array, _Path]] = None,
    certificate: bool = True,
    svg: Optional[_Path] = None,
    output: Optional[_Path] = None,
    candidates: Optional[Union[_Array, _Path]] = None,
    payloads: Optional[Sequence[float]] = None,
    progress: Optional[_Progress] = None,
) -> PlanResult:
    """Designs a plan of m poses; ``result["poses"]`` is (m, n), degrees.
    ``candidates`` selects the poses from a pool, with a certified efficiency bound.
    ``payloads`` (kg) lets the design choose each pose's payload (an arm with
    compliant joints, whose poses end with their payload column)."""

def evaluate(
    arm: Arm,
    poses: Union[_Array, _Path],
    *,
    sigma: Optional[float] = None,
    test_poses: Optional[Union[_Array, _Path]] = None,
    svg: Optional[_Path] = None,
    map: Optional[_Path] = None,
    candidates: Optional[Union[_Array, _Path]] = None,
    seed: Optional[int] = None,  # None: 1
) -> EvaluateResult:
    """Scores a plan; an unidentifiable plan gives ``identifiable: False``. The
    D-efficiency is measured against ``plan``'s reference (``candidates``, ``seed``)."""

def synth(
    arm: Arm,
    poses: Union[_Array, _Path],
    errors: _Errors,
    *,
    sigma: Optional[float] = None,
    seed: Optional[int] = None,  # None: 1
    output: Optional[_Path] = None,
) -> npt.NDArray[np.float64]:
    """Virtual measurements, (m, n + d): q1..qn (degrees), then the observed columns
    (x, y of a planar arm)."""

def identify(
    arm: Arm,
    data: Union[_Array, Tuple[_Array, _Array], _Path],
    *,
    method: Optional[Literal["exact", "iterative"]] = None,
    robust: Optional[Union[bool, Literal["huber", "tukey"]]] = None,
    validate: Optional[Union[_Array, Tuple[_Array, _Array], _Path]] = None,
    output: Optional[_Path] = None,
    report: Optional[_Path] = None,
    urdf_out: Optional[_Path] = None,
    urdf_unit: Literal["mm", "m"] = "mm",
    progress: Optional[_Progress] = None,
) -> IdentifyResult:
    """Identifies the geometric errors from measurements; ``validate`` (held-out
    measurements, planar or spatial) adds the nominal and calibrated errors there;
    ``urdf_out`` writes the calibrated URDF (``urdf_unit``: a planar robot file's
    length unit; a robot file with ``urdf`` has its own)."""

def simulate(
    arm: Arm,
    poses: Union[_Array, _Path],
    errors: _Errors,
    *,
    sigma: Optional[float] = None,
    trials: Optional[int] = None,  # None: 10000
    seed: Optional[int] = None,  # None: 2011
    method: Optional[Literal["exact", "iterative"]] = None,
    progress: Optional[_Progress] = None,
) -> SimulateResult:
    """Monte Carlo spread of the identified errors against the prediction."""

def compensate(
    arm: Arm,
    errors: _Errors,
    targets: Union[_Array, _Path],
    *,
    tolerance: Optional[float] = None,
    output: Optional[_Path] = None,
) -> CompensateResult:
    """Joint commands for targets; ``result["q"]`` is (k, n), degrees. ``tolerance``
    (length unit) bounds the position error, and for a spatial pose target L·‖Δρ‖ too."""

def information(arm: Arm, poses: Union[_Array, _Path]) -> _F64:
    """(p, p): the plan's information on the reported parameters at the nominal arm,
    whitened by its noise at sigma, per degree for an angle."""

def estimable(arm: Arm, truth: _Errors) -> dict[str, float]:
    """The estimable part of known true errors: what a noise-free ``identify``
    estimates, by name (docs/theory.md §9)."""

def to_json(result: Mapping[str, Any]) -> str:
    """The CLI's ``--json`` text of a result."""

def save_errors(result: Mapping[str, Any], path: _Path, *, arm: Optional[Arm] = None) -> None:
    """Writes an identify result as an errors file (``identify -o``); a planar result
    needs its ``arm``."""

def load_errors(path: _Path, *, arm: Optional[Arm] = None) -> dict[str, Any]:
    """Reads an errors file into a dict that ``errors=`` takes; a planar file needs its
    ``arm``."""

def _restore_arm(state: Any) -> Arm:
    """Rebuilds a pickled ``Arm`` (what ``Arm.__reduce__`` names)."""
