"""gearopt: tooth numbers and mesh phasing of two-stage spur and helical reducers.

The phasing angle phi_2 between the two meshes of a two-stage reducer (the
key or spline clocking of the intermediate shaft) changes how it vibrates;
gearopt checks whether it matters for a design, finds the mounting that
vibrates least with a nonlinear torsional model, and writes design-review
reports. This module is the Rust library's front door from Python::

    import gearopt
    d = gearopt.Design.load("designs/ev-reducer.toml")
    r = d.check()                      # as `gearopt check --json`
    print(r.decision)
    s = d.sweep(speed_rpm=(2000, 16000, 500), phi2=r.optimal_phi2)
    s.columns.speed_rpm, s.columns.rms_dq1   # numpy arrays, as sweep.csv

Results are what the CLI prints with ``--json``: dicts (readable as
attributes too, ``r.decision`` or ``r["decision"]``), lists, numbers, and
``None`` where the JSON has ``null``; the columns of sweeps and curves are
numpy arrays. Units are the CLI's: rpm, N m, um, N, dB, degrees. Long
computations release the GIL. Errors raise :class:`InputError` (bad input:
the CLI's exit 2, with ``field``, ``value`` and ``expected`` for a value out
of range) or :class:`RunError` (a failed run: exit 1), both
:class:`GearoptError`, with the CLI's messages. The models and the figures
are explained in the repository's docs/model.md and docs/advice.md.
"""

from __future__ import annotations

import os
from typing import Any, Callable, Iterable, Optional, Sequence, Tuple, Union

import numpy as np

from . import _gearopt as _native
from ._gearopt import GearoptError, InputError, RunError, __version__

__all__ = [
    "Design",
    "GearoptError",
    "InputError",
    "Result",
    "RunError",
    "recommend",
    "__version__",
]

#: A progress callback: called with the number of simulations just
#: finished, from worker threads (e.g. ``tqdm(total=d.check_work().simulations).update``).
Progress = Optional[Callable[[int], Any]]

#: A set of values: one number, a sequence or array of them, or a tuple
#: ``(start, stop, step)`` read as the CLI's ``A:B:STEP`` (stop included).
Values = Union[float, Tuple[float, float, float], Sequence[float], np.ndarray]


class Result(dict):
    """A result as the CLI's JSON: a dict whose keys read as attributes too.

    Nested objects are :class:`Result` as well; ``to_dict()`` gives plain
    dicts and lists (numpy arrays as lists), e.g. for ``json.dumps``. A key
    that is also a dict method (``values``, ``items``, ``keys``, ``copy``)
    reads only by index: ``level["values"]``.
    """

    def __init__(self, value: dict):
        super().__init__({k: _wrap(v) for k, v in value.items()})

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError:
            raise AttributeError(
                f"result has no field {name!r}; fields: {', '.join(self.keys())}"
            ) from None

    def __dir__(self):
        return list(self.keys()) + list(super().__dir__())

    def to_dict(self) -> dict:
        """The result as plain dicts, lists and numbers."""
        return _plain(self)


def _wrap(v: Any) -> Any:
    if isinstance(v, dict) and not isinstance(v, Result):
        return Result(v)
    if isinstance(v, list):
        return [_wrap(x) for x in v]
    return v


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return v.tolist()
    return v


def _values(field: str, v: Optional[Values]) -> Optional[list]:
    """A list of floats from one value, a sequence, an array or a range tuple."""
    if v is None:
        return None
    if isinstance(v, tuple) and len(v) == 3:
        return _native.range(field, float(v[0]), float(v[1]), float(v[2]))
    try:
        a = np.asarray(v, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(
            f"invalid {field} = {v!r}: expected a number, a sequence of numbers "
            f"or a tuple (start, stop, step)"
        ) from None
    return a.tolist()


def _toml(value: Any) -> str:
    """A Python value as the TOML text of ``--set key=value``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, np.integer, np.floating)):
        return repr(float(value)) if isinstance(value, (float, np.floating)) else str(value)
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple, np.ndarray)):
        items = [
            '"' + x.replace("\\", "\\\\").replace('"', '\\"') + '"' if isinstance(x, str) else _toml(x)
            for x in list(value)
        ]
        return "[" + ", ".join(items) + "]"
    raise InputError(f"invalid value {value!r}: expected a number, true/false, text or a list")


class Design:
    """A checked design and the model built from it (``gearopt::Design``).

    Make one with :meth:`load` (a design file, docs/design-file.md) or
    :meth:`from_toml`; every change (:meth:`set`, :meth:`load_case`) makes a
    new design, checked again, so a design and its model never disagree.
    """

    __slots__ = ("_d",)

    def __init__(self, native: "_native.Design"):
        self._d = native

    @classmethod
    def load(cls, path: Union[str, os.PathLike]) -> "Design":
        """The design file at ``path`` (TOML), checked.

        Raises :class:`InputError` for a missing file, a parse error (with
        its line) or a value out of range (naming its key).
        """
        return cls(_native.Design.load(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str) -> "Design":
        """The design written in ``text`` (the design-file format), checked."""
        return cls(_native.Design.from_toml(text))

    def set(self, key: str, value: Any) -> "Design":
        """The design with ``key`` (dotted, e.g. ``"mesh.damping_ratio"``) set
        to ``value``, as ``--set key=value``: a number, ``True``/``False``, a
        list, or text (TOML text or a bare word, as on the command line)."""
        return Design(self._d.with_value(key, _toml(value)))

    def load_case(self, name: str) -> "Design":
        """The design as it runs in its load case ``name`` (``[[load_case]]``:
        its torque, band and flank)."""
        return Design(self._d.load_case(name))

    @property
    def name(self) -> str:
        """The design's name."""
        return self._d.name

    @property
    def warnings(self) -> list:
        """Values that are valid but unlikely (unit slips), as sentences."""
        return self._d.warnings

    @property
    def load_cases(self) -> list:
        """The names of the design's load cases (empty: one full-load case)."""
        return self._d.load_cases

    def __repr__(self) -> str:
        return f"gearopt.Design({self.name!r})"

    def check(self, *, progress: Progress = None) -> Result:
        """Does phasing matter, and where to mount? As ``gearopt check --json``
        (but ``jumps``): ``decision``, ``matters``, ``optimal_phi2``,
        ``mounting_angle_deg``, ``reduction_vs_worst_pct`` with
        ``uncertainty_pp``, the objective's grid, loads, rating, resonances,
        the load cases. Seconds to minutes (docs/advice.md);
        :meth:`check_work` estimates it first."""
        return Result(self._d.check(progress))

    def phi2_of_mounting(self, mounting_angle_deg: float) -> float:
        """The phasing phi_2 (cycles of the stage-2 mesh, in [0, Phi_2)) that a
        mounting angle (deg) gives: the inverse of ``check().mounting``
        (absolute from a tooth centreline of gear 2 with a layout angle on a
        physical design, else the turn of gear 3 from phi_2 = 0;
        docs/mounting-datum.md). Reads the phasing of a gearbox as built."""
        return self._d.phi2_of_mounting(float(mounting_angle_deg))

    def check_work(self) -> Result:
        """The estimated work of :meth:`check` before it runs (as ``gearopt
        check --dry-run --json``): ``simulations``, RK4 ``steps`` (expected)
        and ``steps_max``, ``memory_bytes``, and ``seconds`` /
        ``seconds_max`` on this machine's threads. Call it before a check
        that may be long; the library itself refuses nothing."""
        return Result(self._d.check_work())

    def simulate(
        self,
        speed_rpm: Optional[float] = None,
        *,
        omega1: Optional[float] = None,
        phi2: Optional[float] = None,
        orders: int = 3,
    ) -> Result:
        """One operating point (``gearopt simulate``) at ``speed_rpm`` (input
        speed, rpm) or ``omega1`` (dimensionless), phasing ``phi2`` in [0, 1)
        (default the design's): RMS of the six states, period, separation,
        mesh forces and ``orders`` mesh orders per stage. Without a speed:
        the middle of the band."""
        return Result(self._d.simulate(speed_rpm, omega1, phi2, orders))

    def sweep(
        self,
        speed_rpm: Optional[Values] = None,
        *,
        omega1: Optional[Values] = None,
        phi2: Optional[Values] = None,
        direction: Optional[str] = None,
        orders: int = 3,
        progress: Progress = None,
    ) -> Result:
        """A sweep (``gearopt sweep``) over ``speed_rpm`` (rpm) or ``omega1``,
        for each ``phi2`` (default the design's), independent points or with
        ``direction`` ``"up"``, ``"down"`` or ``"both"`` continuation.

        The result has ``points`` and ``unbounded`` as ``--json`` and
        ``columns``: the columns of ``sweep.csv`` by header (``speed_rpm``,
        ``rms_dq1``, ``dynamic_mesh_force1_rms_n``,
        ``stage1_order1_force_db_re_1n``, ...), numbers as float64 arrays
        (NaN where the CSV cell is empty), ``direction``, ``period`` and
        ``converged`` as lists of words.
        """
        return Result(
            self._d.sweep(
                _values("speed_rpm", speed_rpm),
                _values("omega1", omega1),
                _values("phi2", phi2),
                direction,
                orders,
                progress,
            )
        )

    def stiffness(self) -> Result:
        """The mesh stiffness of both stages (``gearopt stiffness --json``):
        potential-energy curve (N/m), ISO 6336-1 c_gamma_alpha beside it,
        contact ratios, the Fourier series; ``curve`` holds the curve over a
        mesh cycle as arrays (``stage``, ``psi``, ``g_exact``, ``g_fourier``,
        ``k_exact_n_per_m``, ``k_fourier_n_per_m``)."""
        return Result(self._d.stiffness())

    def loaded_te(
        self, torques_nm: Optional[Iterable[float]] = None, *, relief_over_range: bool = False
    ) -> Result:
        """The loaded transmission error (``gearopt te --json``): TE over a
        mesh cycle at the design torque, the Harris map over ``torques_nm``
        (N m, negative: the coast flank), the tip relief search."""
        t = None if torques_nm is None else [float(x) for x in torques_nm]
        return Result(self._d.loaded_te(t, relief_over_range))

    def report(
        self,
        out: Union[str, os.PathLike],
        *,
        command: Optional[str] = None,
        progress: Progress = None,
    ) -> Result:
        """Write the design review (``gearopt report``) to ``out`` (a ``.md``
        path in an existing folder; figures beside it, every file written
        atomically). Returns ``report``, ``files`` and the ``check``.
        ``command`` is the line the footer shows (default "library call")."""
        return Result(self._d.report(os.fspath(out), command, progress))


def recommend(
    ratio: Union[str, float],
    *,
    base: Optional[Design] = None,
    allow_implausible: bool = False,
    tolerance: Union[str, float] = "0.01",
    teeth: Tuple[int, int] = (17, 150),
    stage_ratio: Tuple[float, float] = (1.0, 7.0),
    allow_undercut: bool = False,
    min_contact_ratio: float = 1.2,
    pool: int = 12,
    references: int = 3,
    top: int = 3,
    out: Optional[Union[str, os.PathLike]] = None,
    command: Optional[str] = None,
    progress: Progress = None,
) -> Result:
    """Tooth sets and their phasing for the overall ratio ``ratio``
    (``gearopt recommend --json``) on ``base`` (default the built-in e-axle):
    enumerated, sized within the limits, the ``pool`` lightest analysed with
    the dynamic model, ranked. With ``out`` (a ``.md`` path) the report too.
    The defaults are the CLI's; the built-in run takes about a minute or two.
    ``progress(n)`` is called as simulations finish.
    """
    return Result(
        _native.recommend(
            str(ratio),
            None if base is None else base._d,
            allow_implausible,
            str(tolerance),
            tuple(teeth),
            tuple(float(x) for x in stage_ratio),
            allow_undercut,
            float(min_contact_ratio),
            int(pool),
            int(references),
            int(top),
            None if out is None else os.fspath(out),
            command,
            progress,
        )
    )
