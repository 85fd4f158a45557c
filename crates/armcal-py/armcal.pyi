"""armcal: design of experiments and calibration for robot arms.

Angles are in degrees and lengths in the robot file's unit, everywhere. Results are
dicts with the keys of the matching CLI command's ``--json`` document
(docs/formats.md); their numeric arrays are float64 numpy arrays.
"""

from os import PathLike
from typing import Any, Literal, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, "PathLike[str]"]
_Array = npt.ArrayLike
_Errors = Union[Mapping[str, Any], _Path]
_Result = dict[str, Any]

class InputError(ValueError):
    """Bad input: a file, an array or an argument is wrong (the CLI exits 2)."""

class UnusableResultError(RuntimeError):
    """The input was valid but the result is not usable (the CLI exits 1)."""

    result: _Result
    """For ``compensate``: the whole result, with the unreachable targets."""

class Arm:
    """A robot arm, one type for every kind: a planar n-link arm (nominal link lengths,
    joint limits in degrees, base offset, measurement sigma in the length unit, the
    region the measuring device sees) or, from a robot file with ``urdf``, a spatial
    serial arm (``model == "spatial"``). Every function takes any arm."""

    def __init__(
        self,
        *,
        lengths: Sequence[float],
        joint_min: Optional[Sequence[float]] = None,
        joint_max: Optional[Sequence[float]] = None,
        base_offset: bool = False,
        sigma: Optional[float] = None,
        name: Optional[str] = None,
        region: Optional[Mapping[str, Sequence[float]]] = None,
    ) -> None: ...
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
) -> _Result:
    """Designs a plan of m poses; ``result["poses"]`` is (m, n), degrees.
    ``candidates`` selects the poses from a pool, with a certified efficiency bound."""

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
) -> _Result:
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
) -> _Result:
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
) -> _Result:
    """Monte Carlo spread of the identified errors against the prediction."""

def compensate(
    arm: Arm,
    errors: _Errors,
    targets: Union[_Array, _Path],
    *,
    tolerance: Optional[float] = None,
    output: Optional[_Path] = None,
) -> _Result:
    """Joint commands for targets; ``result["q"]`` is (k, n), degrees. ``tolerance``
    (length unit) bounds the position error, and for a spatial pose target L·‖Δρ‖ too."""
