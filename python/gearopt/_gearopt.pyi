"""Type stubs of the native half of gearopt (built from python/src/lib.rs).

Use the documented API of ``gearopt`` (python/gearopt/__init__.py); these
functions return the CLI's ``--json`` results as plain dicts and lists.
"""

from typing import Any, Callable, Optional, Tuple

_Progress = Optional[Callable[[int], Any]]

__version__: str

class GearoptError(Exception):
    """Every error gearopt raises."""

    field: Optional[str]
    value: Optional[str]
    expected: Optional[str]

class InputError(GearoptError):
    """Bad input (the CLI's exit 2); ``field``, ``value``, ``expected`` name a value out of range."""

class RunError(GearoptError):
    """A failed run (the CLI's exit 1): a diverging integration, a file that cannot be written."""

class Design:
    """A checked design and its model (``gearopt::Design``)."""

    @staticmethod
    def load(path: str) -> Design: ...
    @staticmethod
    def from_toml(text: str) -> Design: ...
    def with_value(self, key: str, value: str) -> Design: ...
    def load_case(self, name: str) -> Design: ...
    @property
    def name(self) -> str: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def load_cases(self) -> list[str]: ...
    def check(self, progress: _Progress = None) -> dict[str, Any]: ...
    def phi2_of_mounting(self, mounting_angle_deg: float) -> float: ...
    def check_work(self) -> dict[str, Any]: ...
    def simulate(
        self,
        speed_rpm: Optional[float] = None,
        omega1: Optional[float] = None,
        phi2: Optional[float] = None,
        orders: int = 3,
    ) -> dict[str, Any]: ...
    def sweep(
        self,
        speed_rpm: Optional[list[float]] = None,
        omega1: Optional[list[float]] = None,
        phi2: Optional[list[float]] = None,
        direction: Optional[str] = None,
        orders: int = 3,
        progress: _Progress = None,
    ) -> dict[str, Any]: ...
    def stiffness(self) -> dict[str, Any]: ...
    def loaded_te(
        self, torques_nm: Optional[list[float]] = None, relief_over_range: bool = False
    ) -> dict[str, Any]: ...
    def report(
        self, out: str, command: Optional[str] = None, progress: _Progress = None
    ) -> dict[str, Any]: ...

def range(field: str, a: float, b: float, step: float) -> list[float]: ...
def recommend(
    ratio: str,
    base: Optional[Design] = None,
    allow_implausible: bool = False,
    tolerance: str = "0.01",
    teeth: Tuple[int, int] = (17, 150),
    stage_ratio: Tuple[float, float] = (1.0, 7.0),
    allow_undercut: bool = False,
    min_contact_ratio: float = 1.2,
    pool: int = 12,
    references: int = 3,
    top: int = 3,
    out: Optional[str] = None,
    command: Optional[str] = None,
    progress: _Progress = None,
) -> dict[str, Any]: ...
