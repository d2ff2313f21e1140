"""OBLMOPSO: the paper's opposition-based multi-objective PSO (Algorithm 1), every choice a documented setting.

One iteration (see ``docs/optim.md`` for sources and the reasoning behind each default):

1. velocity ``v = chi * (w v + c1 r1 (pbest - x) + c2 r2 (leader - x))`` (paper eq. 12, with r1, r2 ~ U[0, 1] per
   particle and dimension), clamped to ``+-vmax_fraction * (xu - xl)``; position ``x += v`` (eq. 13); a coordinate
   that leaves the box is put on the wall and its velocity multiplied by ``bound_velocity``;
2. polynomial mutation of a random ``mutation_fraction`` of the particles (SMPSO's turbulence);
   archive recombination: a random share of the particles (``recombination_share``, rising with the budget spent)
   takes instead an SBX + polynomial-mutation child of two archive leaders; while a constrained problem has no
   feasible point yet (``feasibility_first``), the parents are chosen by tournament on violation from the least
   violated points evaluated so far (``feasibility_pool``) and every moved particle is mutated;
3. the whole swarm is evaluated in one batch; pbest is replaced unless it constraint-dominates the new point;
   the bounded crowding archive is updated; leaders are drawn from it by binary tournament on crowding (with 3 or
   more objectives, among the members no other member alpha-dominates, ``leader_alpha``);
4. with probability ``1 - jcr`` (the paper's ``rand(0,1) > jcr``) the ``n_op`` worst particles are reflected to
   their opposites ``a + b - x``, which are evaluated in a second batch, and either replace them (the paper) or
   compete with the swarm for the N slots (ODE-style selection).

With ``n_obj == 1`` the archive holds the single best point (gbest under Deb's feasibility rules) and the algorithm
is OBL-PSO, the single-objective form behind the paper's BFV/VTR stopping rule.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from enum import Enum, StrEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._checks import bool_problem, distribution_index_problem, int_problem, number_problem
from .base import Algorithm
from .operators import polynomial_mutation, sbx_crossover
from .opposition import OppositionBounds, OppositionMode, opposite, opposition_box, worst_indices
from .pareto import Archive, dominates, rank_crowding_order

__all__ = ["OBLMOPSO", "PAPER_SETTINGS", "OBLMOPSOSettings", "Phase", "Velocity"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


class Velocity(StrEnum):
    """Preset for the velocity constants; explicit ``w``, ``c1``, ``c2`` settings override the preset.

    ``SMPSO`` (Nebro et al. 2009): w = 0.1, c1, c2 ~ U[1.5, 2.5] per particle and iteration, Clerc's constriction
    chi(c1 + c2) and polynomial mutation on 15 % of the particles; the wall is absorbing (velocity set to 0),
    not SMPSO's bounce (x -1), because the bounce measured worse on ZDT1-3 (docs/optim.md).
    ``CLERC_KENNEDY`` (Clerc & Kennedy 2002): the constricted constants w = 0.7298, c1 = c2 = 1.49618, an absorbing
    wall (velocity set to 0) and no mutation.
    ``AUTO``: SMPSO for several objectives, Clerc-Kennedy for one.
    """

    AUTO = "auto"
    SMPSO = "smpso"
    CLERC_KENNEDY = "clerc_kennedy"


class Phase(StrEnum):
    """What the next ``ask`` returns."""

    INIT = "init"
    MOVE = "move"
    OPPOSE = "oppose"


Coef = float | tuple[float, float]


@dataclass(frozen=True)
class OBLMOPSOSettings:
    """Settings of :class:`OBLMOPSO` (``None`` means "from the ``velocity`` preset").

    Attributes:
        swarm_size: number of particles N.
        archive_size: capacity of the external archive (several objectives; one objective keeps 1, the gbest);
            ``None``: 100 for 2 objectives, 200 for 3 or more.
        archive_truncation: how an overfull archive is thinned, one point at a time: ``hv`` (smallest exact 2-D
            hypervolume contribution), ``nearest`` (closest to its nearest neighbour, SPEA2-style), ``crowding``
            (smallest crowding distance), or ``auto`` (``hv`` for 2 objectives, ``nearest`` for more).
        velocity: preset of the constants below, see :class:`Velocity`.
        w: inertia weight.
        c1, c2: cognitive and social coefficients, a float or a range ``(lo, hi)`` drawn per particle per iteration.
        constriction: multiply the new velocity by Clerc's chi(c1 + c2) = 2 / |2 - phi - sqrt(phi^2 - 4 phi)| when
            phi = c1 + c2 > 4 (chi = 1 otherwise).
        r_per_dimension: draw r1, r2 per particle and dimension (True, paper eq. 12), per particle (False, as in
            jMetal's SMPSO), or per dimension for a random share q in [0, 1] of the particles in each move and per
            particle for the rest; ``None``: from the preset (0.5 for ``smpso``, True for ``clerc_kennedy``).
            Per-particle r keeps the step on the line to pbest and leader, which is what converges the multimodal
            distance variables of DTLZ1/DTLZ3; per-dimension r spreads the front (ZDT3, MW2); see docs/optim.md.
        signed_constriction: ``False``: Clerc's chi > 0; ``True``: jMetal's chi without the absolute value, < 0
            whenever phi > 4, which reverses the whole step of about half the particles each iteration and gets
            the swarm off local fronts (ZDT4, DTLZ1); ``decay`` (default): signed for a particle with probability
            1 - t / T (t evaluations of the budget T, 0.5 without a budget), so the reversals explore early and
            fade out for the final convergence.
        vmax_fraction: velocity bound as a fraction of the box width ``xu - xl`` (SMPSO: 0.5).
        bound_velocity: factor applied to a velocity component whose position hit a wall (-1 bounce, 0 absorb).
        mutation_fraction: expected fraction of particles given polynomial mutation each iteration.
        mutation_eta: distribution index of the polynomial mutation, of the mutated particles and of the
            recombination children (5; the paper preset and Deb's NSGA-II code: 20). The smaller index takes larger
            steps, which is what reaches the far end of MW6's front (issue 14, fifth round; docs/optim.md).
        opposition: enable the opposition step (False gives plain PSO/MOPSO, the ablation).
        jcr: the opposition step runs when U(0, 1) > jcr (paper, line 14), i.e. with probability ``1 - jcr``.
        n_op: number of worst particles reflected per opposition step (``None``: 20 % of the swarm, at least 1).
        opposition_bounds: ``static`` (problem box, as in the paper) or ``dynamic`` (the swarm's min/max, ODE).
        opposition_mode: ``replace`` (the paper) or ``select`` (best N of P U OP).
        domain_init: use the problem's ``initial_points`` and ``screen`` hooks to build the start swarm.
        screen_budget: maximum number of random candidates evaluated beyond the first batch while screening
            (``None``: 5 x swarm_size). Every one of them counts toward NFC.
        constraint_handling: ``feasibility`` (Deb's rules everywhere, the paper) or ``epsilon`` (the epsilon-level
            comparison of Takahama & Sakai 2006 for pbest, leaders and "worst": a violation <= eps counts as
            feasible, with eps(t) = eps0 (1 - t / T_c)^cp falling to 0 at T_c; the archive, and so the answer,
            always uses the plain rules). It needs the budget (``minimize`` passes it); without one it is plain
            ``feasibility``. ``auto`` (default): ``epsilon`` when the problem has equality constraints, else
            ``feasibility`` (on the inequality-constrained benchmarks epsilon measured no better, see docs).
        epsilon_theta: eps0 is the violation of the ``ceil(theta N)``-th least violated particle of the start swarm.
        epsilon_cp: the exponent cp of the schedule.
        epsilon_until: T_c as a fraction of the budget.
        recombination_share: the largest share of the particles that, in a move, take an archive-recombination
            child instead of the velocity step: SBX (Deb & Agrawal 1995, ``recombination_eta``, probability 0.9 per
            pair and 0.5 per variable) of two leaders drawn like the velocity's leaders, then polynomial mutation
            (1 / n per variable); the particle's velocity is set to 0. ``None``: from the preset (0.7 for ``smpso``,
            0 for ``clerc_kennedy``). It refines the distance variables the velocity step converges slowly on
            (WFG, DTLZ3; see docs/optim.md).
        recombination_schedule: ``rise`` (default): the share grows as ``recombination_share * t / (ramp T)`` up to
            ``recombination_share`` at ``ramp T`` (``recombination_ramp``; half of the share without a budget), so
            the swarm explores first and recombines later; ``constant``: always ``recombination_share``.
        recombination_ramp: the fraction of the budget at which the ``rise`` schedule reaches its full share (0.33;
            1 spreads the rise over the whole budget, as in issue 14's third round).
        recombination_eta: the SBX distribution index (15, as in NSGA-II's and pymoo's defaults).
        feasibility_first: while a constrained problem has no feasible point in the archive, every moved particle
            gets polynomial mutation and the full ``recombination_share`` recombines pbests picked by binary
            tournament on violation, instead of following the single least violated archive point; ``None``: from
            the preset (on for ``smpso``, off for ``clerc_kennedy``).
        leader_alpha: with 3 or more objectives, the velocity leaders and the recombination parents are drawn
            (binary tournament on crowding) only from the archive members that no other member alpha-dominates
            (Ikeda et al. 2001; objectives scaled to the archive's range; see ``pareto.alpha_dominated``), which
            keeps dominance-resistant points (far out in one objective for a tiny gain in another, common on
            degenerate and biased 3-objective fronts such as WFG3) from guiding the swarm. The archive itself, and
            so the answer, is unchanged. 0 switches it off (the paper preset); ignored for 1 and 2 objectives.
        feasibility_pool: in the feasibility-first phase, the parents come from the ``feasibility_pool`` least
            violated distinct points evaluated so far (binary tournament on violation), like NSGA-II's population
            while nothing is feasible; 0: from the pbests. ``None``: from the preset (100 for ``smpso``, 0 for
            ``clerc_kennedy``).
    """

    swarm_size: int = 40
    archive_size: int | None = None
    archive_truncation: str = "auto"
    velocity: Velocity = Velocity.AUTO
    w: float | None = None
    c1: Coef | None = None
    c2: Coef | None = None
    constriction: bool | None = None
    vmax_fraction: float = 0.5
    r_per_dimension: bool | float | None = None
    signed_constriction: bool | str = "decay"
    bound_velocity: float | None = None
    mutation_fraction: float | None = None
    mutation_eta: float = 5.0
    opposition: bool = True
    jcr: float = 0.7
    n_op: int | None = None
    opposition_bounds: OppositionBounds = OppositionBounds.STATIC
    opposition_mode: OppositionMode = OppositionMode.REPLACE
    domain_init: bool = True
    screen_budget: int | None = None
    signed_hold: float = 0.0
    constraint_handling: str = "auto"
    epsilon_theta: float = 0.2
    epsilon_cp: float = 5.0
    epsilon_until: float = 0.8
    recombination_share: float | None = None
    recombination_schedule: str = "rise"
    recombination_eta: float = 15.0
    feasibility_first: bool | None = None
    feasibility_pool: int | None = None
    recombination_ramp: float = 0.33
    leader_alpha: float = 0.2

    def __post_init__(self) -> None:
        # Accept plain strings for the enums (from TOML/CLI) but store the enum.
        wrong: list[str | None] = []
        for name, kind in (("velocity", Velocity), ("opposition_bounds", OppositionBounds),
                           ("opposition_mode", OppositionMode)):
            try:
                object.__setattr__(self, name, kind(getattr(self, name)))
            except ValueError:
                wrong.append(f"{name} = {getattr(self, name)!r}: must be one of "
                             + ", ".join(repr(m.value) for m in kind))
        # the types first: a string or a list where a number is expected would fail a range check with a TypeError
        # that does not name the setting
        wrong += [number_problem(n, getattr(self, n)) for n in _NUMBERS if getattr(self, n) is not None or n in
                  _REQUIRED_NUMBERS]
        wrong += [bool_problem(n, getattr(self, n)) for n in ("opposition", "domain_init", "constriction",
                                                               "feasibility_first") if getattr(self, n) is not None]
        for name in ("c1", "c2"):  # a TOML array is a list: store the (lo, hi) range as the tuple it means
            if isinstance(getattr(self, name), list):
                object.__setattr__(self, name, tuple(getattr(self, name)))
        checks = [
            int_problem("swarm_size", self.swarm_size, 2),
            None if self.archive_size is None else int_problem("archive_size", self.archive_size, 1),
            None if self.n_op is None else int_problem("n_op", self.n_op, 0),
            None if self.feasibility_pool is None else int_problem("feasibility_pool", self.feasibility_pool, 0),
            None if self.screen_budget is None else int_problem("screen_budget", self.screen_budget, 0),
            distribution_index_problem("mutation_eta", self.mutation_eta),
            distribution_index_problem("recombination_eta", self.recombination_eta),
        ]
        problems = [c for c in checks if c is not None]
        named = [w for w in wrong if w is not None]
        if named:  # the range checks below need numbers: report the types (and sizes) found so far
            raise ValueError("invalid OBLMOPSO settings: " + "; ".join(named + problems))
        if self.archive_truncation not in ("auto", "crowding", "hv", "nearest"):
            problems.append(f"archive_truncation = {self.archive_truncation!r}: must be 'auto', 'crowding', 'hv' or "
                            "'nearest'")
        for name in ("w", "bound_velocity"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)):
                problems.append(f"{name} = {v!r}: must be a finite number (or leave it out for the preset's)")
        if not 0.0 <= self.jcr <= 1.0:
            problems.append(f"jcr must be in [0, 1], got {self.jcr}")
        if self.n_op is not None and checks[0] is None and checks[2] is None and self.n_op > self.swarm_size:
            problems.append(f"n_op must be in [0, swarm_size={self.swarm_size}], got {self.n_op}")
        if not 0.0 < self.vmax_fraction <= 1.0:
            problems.append(f"vmax_fraction must be in (0, 1], got {self.vmax_fraction}")
        if self.mutation_fraction is not None and not 0.0 <= self.mutation_fraction <= 1.0:
            problems.append(f"mutation_fraction must be in [0, 1], got {self.mutation_fraction}")
        if not 0.0 <= self.signed_hold < 1.0:
            problems.append(f"signed_hold must be in [0, 1), got {self.signed_hold}")
        if self.constraint_handling not in ("auto", "feasibility", "epsilon"):
            problems.append(
                f"constraint_handling must be 'auto', 'feasibility' or 'epsilon', got {self.constraint_handling!r}"
            )
        if not 0.0 < self.epsilon_theta <= 1.0:
            problems.append(f"epsilon_theta must be in (0, 1], got {self.epsilon_theta}")
        if not self.epsilon_cp > 0.0:
            problems.append(f"epsilon_cp must be > 0, got {self.epsilon_cp}")
        if not 0.0 < self.epsilon_until <= 1.0:
            problems.append(f"epsilon_until must be in (0, 1], got {self.epsilon_until}")
        if self.recombination_share is not None and not 0.0 <= self.recombination_share <= 1.0:
            problems.append(f"recombination_share must be in [0, 1], got {self.recombination_share}")
        if self.recombination_schedule not in ("rise", "constant"):
            problems.append(f"recombination_schedule must be 'rise' or 'constant', got {self.recombination_schedule!r}")
        if not 0.0 < self.recombination_ramp <= 1.0:
            problems.append(f"recombination_ramp must be in (0, 1], got {self.recombination_ramp}")
        if not 0.0 <= self.leader_alpha < 1.0:
            problems.append(f"leader_alpha must be in [0, 1), got {self.leader_alpha}")
        q = self.r_per_dimension
        if q is not None and not isinstance(q, bool) and not (isinstance(q, int | float) and 0.0 <= q <= 1.0):
            problems.append(f"r_per_dimension must be True, False or a share in [0, 1], got {q!r}")
        if self.signed_constriction not in (False, True, "decay"):
            problems.append(f"signed_constriction must be False, True or 'decay', got {self.signed_constriction!r}")
        for name in ("c1", "c2"):
            c = getattr(self, name)
            values = c if isinstance(c, tuple | list) else () if c is None else (c,)
            if not all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in values):
                problems.append(f"{name} = {c!r}: must be a finite number or a range (lo, hi) of finite numbers")
            elif isinstance(c, tuple) and (len(c) != 2 or c[0] > c[1]):
                problems.append(f"{name} range must be (lo, hi) with lo <= hi, got {c}")
        if problems:
            raise ValueError("invalid OBLMOPSO settings: " + "; ".join(problems))

    @classmethod
    def paper(cls, **overrides: Any) -> OBLMOPSOSettings:
        """The paper's Algorithm 1 as this package implemented it before the general defaults (see ``docs/optim.md``).

        Every field is spelled out, so a later change of a default cannot change this preset: with the same seed,
        ``OBLMOPSO.paper()`` gives bit for bit the result the defaults gave up to commit 5800936 (a test pins it
        on ZDT1, DTLZ2 and two single-objective problems). The gait reproduction (Table 2) uses it.
        """
        base = cls(**PAPER_SETTINGS)
        return dataclasses.replace(base, **overrides) if overrides else base

    def as_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        for k, v in out.items():
            if isinstance(v, Enum):
                out[k] = v.value
            elif isinstance(v, tuple):
                out[k] = list(v)
        return out


#: the real-valued settings checked by range (those of _REQUIRED_NUMBERS may not be None); the distribution indices
#: have their own check
_NUMBERS = ("w", "vmax_fraction", "bound_velocity", "mutation_fraction", "jcr", "signed_hold", "epsilon_theta",
            "epsilon_cp", "epsilon_until", "recombination_share", "recombination_ramp", "leader_alpha")
_REQUIRED_NUMBERS = frozenset(("vmax_fraction", "jcr", "signed_hold", "epsilon_theta", "epsilon_cp", "epsilon_until",
                               "recombination_ramp", "leader_alpha"))


#: The paper preset (:meth:`OBLMOPSOSettings.paper`): every field, with the values that were the defaults up to
#: commit 5800936. New settings get the value that switches them off here, so the preset never changes.
PAPER_SETTINGS: dict[str, Any] = {
    "swarm_size": 40,
    "archive_size": 100,
    "archive_truncation": "auto",
    "velocity": Velocity.AUTO,
    "w": None,
    "c1": None,
    "c2": None,
    "constriction": None,
    "vmax_fraction": 0.5,
    "r_per_dimension": True,
    "signed_constriction": False,
    "bound_velocity": None,
    "mutation_fraction": None,
    "mutation_eta": 20.0,
    "opposition": True,
    "jcr": 0.7,
    "n_op": None,
    "opposition_bounds": OppositionBounds.STATIC,
    "opposition_mode": OppositionMode.REPLACE,
    "domain_init": True,
    "screen_budget": None,
    "signed_hold": 0.0,
    "constraint_handling": "feasibility",
    "epsilon_theta": 0.2,
    "epsilon_cp": 5.0,
    "epsilon_until": 0.8,
    "recombination_share": 0.0,
    "recombination_schedule": "rise",
    "recombination_eta": 15.0,
    "feasibility_first": False,
    "feasibility_pool": 0,
    "recombination_ramp": 1.0,
    "leader_alpha": 0.0,
}


@dataclass(frozen=True)
class _Resolved:
    w: float
    c1: tuple[float, float]
    c2: tuple[float, float]
    constriction: bool
    bound_velocity: float
    mutation_fraction: float
    r_per_dimension: bool | float
    recombination_share: float
    feasibility_first: bool
    feasibility_pool: int


_PRESETS = {
    Velocity.SMPSO: _Resolved(0.1, (1.5, 2.5), (1.5, 2.5), True, 0.0, 0.15, 0.5, 0.7, True, 100),
    Velocity.CLERC_KENNEDY: _Resolved(
        0.7298, (1.49618, 1.49618), (1.49618, 1.49618), False, 0.0, 0.0, True, 0.0, False, 0
    ),
}


def _as_range(c: Coef) -> tuple[float, float]:
    return (float(c[0]), float(c[1])) if isinstance(c, tuple) else (float(c), float(c))


def constriction_factor(phi: FloatArray, signed: bool = False) -> FloatArray:
    """Clerc's chi(phi) = 2 / |2 - phi - sqrt(phi^2 - 4 phi)| for phi > 4, else 1.

    ``signed=True`` drops the absolute value, as jMetal's and jMetalPy's SMPSO code does; chi is then negative for
    phi > 4, which reverses the step of about half of the particles in each iteration.
    """
    with np.errstate(invalid="ignore"):
        den = 2.0 - phi - np.sqrt(np.maximum(phi * phi - 4.0 * phi, 0.0))
        chi = 2.0 / (den if signed else np.abs(den))
    return np.where(phi > 4.0, chi, 1.0)


class OBLMOPSO(Algorithm):
    """Opposition-based (multi-objective) particle swarm optimiser; see the module docstring.

    Args:
        settings: an :class:`OBLMOPSOSettings`; keyword ``overrides`` replace individual fields.
    """

    name = "OBLMOPSO"

    def __init__(self, settings: OBLMOPSOSettings | None = None, **overrides: Any) -> None:
        super().__init__()
        base = settings if settings is not None else OBLMOPSOSettings()
        self.settings = dataclasses.replace(base, **overrides) if overrides else base

    @classmethod
    def paper(cls, **overrides: Any) -> OBLMOPSO:
        """The paper's algorithm, exactly as before the general defaults: ``OBLMOPSO(OBLMOPSOSettings.paper())``."""
        return cls(OBLMOPSOSettings.paper(**overrides))

    def settings_dict(self) -> dict[str, Any]:
        return self.settings.as_dict()

    # -- setup ------------------------------------------------------------------------------------------------
    def _resolve(self, n_obj: int) -> _Resolved:
        s = self.settings
        preset = s.velocity
        if preset is Velocity.AUTO:
            preset = Velocity.SMPSO if n_obj > 1 else Velocity.CLERC_KENNEDY
        p = _PRESETS[preset]
        return _Resolved(
            w=p.w if s.w is None else float(s.w),
            c1=p.c1 if s.c1 is None else _as_range(s.c1),
            c2=p.c2 if s.c2 is None else _as_range(s.c2),
            constriction=p.constriction if s.constriction is None else bool(s.constriction),
            bound_velocity=p.bound_velocity if s.bound_velocity is None else float(s.bound_velocity),
            mutation_fraction=p.mutation_fraction if s.mutation_fraction is None else float(s.mutation_fraction),
            r_per_dimension=p.r_per_dimension if s.r_per_dimension is None else s.r_per_dimension,
            recombination_share=(
                p.recombination_share if s.recombination_share is None else float(s.recombination_share)
            ),
            feasibility_first=p.feasibility_first if s.feasibility_first is None else bool(s.feasibility_first),
            feasibility_pool=p.feasibility_pool if s.feasibility_pool is None else int(s.feasibility_pool),
        )

    def _setup(self) -> None:
        p = self.problem
        assert p is not None
        s = self.settings
        self.params = self._resolve(p.n_obj)
        cap = (s.archive_size or (100 if p.n_obj <= 2 else 200)) if p.n_obj > 1 else 1
        self.archive = Archive(cap, p.n_var, p.n_obj, p.n_constr, s.archive_truncation, s.leader_alpha)
        self.phase = Phase.INIT
        N = s.swarm_size
        self.vmax = s.vmax_fraction * (p.xu - p.xl)
        self.n_op = s.n_op if s.n_op is not None else max(1, round(0.2 * N))
        self._seeds = self._load_seeds() if s.domain_init else np.zeros((0, p.n_var))
        self._screening: bool | None = None  # unknown until the problem's screen hook has been called once
        self._screen_left = 5 * N if s.screen_budget is None else s.screen_budget
        self._pool_X = np.zeros((0, p.n_var))
        self._pool_F = np.zeros((0, p.n_obj))
        self._pool_G = np.zeros((0, p.n_constr))
        self._pool_cv = np.zeros(0)
        self._pool_ok = np.zeros(0, dtype=bool)
        self.n_screen_evals = 0
        self.n_opposition_evals = 0
        self.n_opposition_steps = 0
        self.n_recombined = 0
        self._first_init = True
        self.x = np.zeros((0, p.n_var))
        self.nfc = 0
        # The epsilon level (0 = Deb's rules); eps0 is set from the start swarm.
        handling = s.constraint_handling
        if handling == "auto":
            handling = "epsilon" if p.n_eq_constr > 0 else "feasibility"
        self._eps_on = handling == "epsilon" and p.n_constr > 0 and self._max_nfc is not None
        self._eps0 = 0.0
        self.epsilon = 0.0
        self.leader_archive: Archive | None = None
        # Feasibility first with a pool: the least violated distinct points evaluated so far (parents while
        # nothing is feasible).
        self._pool_x = np.zeros((0, p.n_var))
        self._pool_c = np.zeros(0)

    def _load_seeds(self) -> FloatArray:
        p = self.problem
        assert p is not None
        raw = p.initial_points()
        if raw is None:
            return np.zeros((0, p.n_var))
        S = np.atleast_2d(np.asarray(raw, dtype=float))
        if S.ndim != 2 or S.shape[1] != p.n_var:
            raise ValueError(f"initial_points must have shape (k, {p.n_var}), got {S.shape}")
        bad = ~np.isfinite(S) | (S < p.xl) | (S > p.xu)
        if np.any(bad):
            i, j = np.argwhere(bad)[0]
            raise ValueError(
                f"initial_points row {i}, variable {j} = {float(S[i, j])!r} is outside "
                f"[{float(p.xl[j])!r}, {float(p.xu[j])!r}] ({int(bad.any(axis=1).sum())} bad row(s))"
            )
        return S[: self.settings.swarm_size]

    # -- ask --------------------------------------------------------------------------------------------------
    def _ask(self) -> FloatArray:
        if self.phase is Phase.INIT:
            return self._ask_init()
        if self.phase is Phase.MOVE:
            return self._ask_move()
        return self._opp_x

    def _uniform(self, n: int) -> FloatArray:
        p = self.problem
        assert p is not None
        return p.xl + self.rng.random((n, p.n_var)) * (p.xu - p.xl)

    def _ask_init(self) -> FloatArray:
        N = self.settings.swarm_size
        if self._first_init:
            return np.concatenate([self._seeds, self._uniform(N - len(self._seeds))])
        n = min(N - int(self._pool_ok.sum()), self._screen_left)
        return self._uniform(max(n, 1))

    def _ask_move(self) -> FloatArray:
        p = self.problem
        assert p is not None
        rp = self.params
        N, d = self.x.shape
        rng = self.rng
        c1 = rng.uniform(rp.c1[0], rp.c1[1], (N, 1)) if rp.c1[0] < rp.c1[1] else np.full((N, 1), rp.c1[0])
        c2 = rng.uniform(rp.c2[0], rp.c2[1], (N, 1)) if rp.c2[0] < rp.c2[1] else np.full((N, 1), rp.c2[0])
        chi = self._chi(c1 + c2) if rp.constriction else np.ones((N, 1))
        r1, r2 = self._r(N, d)
        # A particle without a valid pbest (only NaN so far) has no cognitive pull; without archive, no social pull.
        pb = np.where(self.pbest_valid[:, None], self.pbest_x, self.x)
        lead = self.leader_archive if self.leader_archive is not None and self.epsilon > 0 else self.archive
        if len(lead):
            leaders = lead.X[lead.select_leaders(rng, N)]
        else:
            leaders = pb
        v = chi * (rp.w * self.v + c1 * r1 * (pb - self.x) + c2 * r2 * (leaders - self.x))
        v = np.clip(v, -self.vmax, self.vmax)
        x = self.x + v
        hit = (x < p.xl) | (x > p.xu)
        x = np.clip(x, p.xl, p.xu)
        v = np.where(hit, rp.bound_velocity * v, v)
        # Feasibility first: while nothing feasible is known, every moved particle is mutated.
        infeasible = rp.feasibility_first and p.n_constr > 0 and not np.any(self.archive.cv == 0)
        if rp.mutation_fraction > 0 or infeasible:
            rows = rng.random(N) < (1.0 if infeasible else rp.mutation_fraction)
            x = polynomial_mutation(x, p.xl, p.xu, rng, eta=self.settings.mutation_eta, rows=rows)
        q = self._recombination_share(infeasible)
        if q > 0.0:
            x, v = self._recombine(x, v, q, infeasible)
        self._next_v = v
        return x

    def _recombination_share(self, infeasible: bool) -> float:
        """The share of particles recombined in this move: ``recombination_share`` times min(1, t / (ramp T))
        (``rise``; 1/2 without a budget) or times 1 (``constant``, and always in the feasibility-first phase)."""
        q = self.params.recombination_share
        if q <= 0.0 or infeasible or self.settings.recombination_schedule == "constant":
            return q
        return q * min(1.0, self.nfc / (self.settings.recombination_ramp * self._max_nfc)) if self._max_nfc else 0.5 * q

    def _recombine(self, x: FloatArray, v: FloatArray, q: float, infeasible: bool) -> tuple[FloatArray, FloatArray]:
        """Replace a random share q of the moved particles by SBX + polynomial-mutation children: of two archive
        leaders (crowding tournaments), or, in the feasibility-first phase, of two points picked by binary
        tournament on violation from the pool of least violated points (the pbests while the pool is off or has
        fewer than 2 members). Outside that phase nothing happens while the archive has fewer than 2 members."""
        p = self.problem
        assert p is not None
        rng = self.rng
        N = x.shape[0]
        rows = np.flatnonzero(rng.random(N) < q)
        n = len(rows)
        if n == 0:
            return x, v
        if infeasible and len(self._pool_c) >= 2:
            m = len(self._pool_c)
            a, b = rng.integers(0, m, (2, n)), rng.integers(0, m, (2, n))
            win = np.where(self._pool_c[a] <= self._pool_c[b], a, b)
            P1, P2 = self._pool_x[win[0]], self._pool_x[win[1]]
        elif infeasible:
            cv = np.where(self.pbest_valid, self.pbest_cv, np.inf)

            def tournament() -> NDArray[np.intp]:
                a, b = rng.integers(0, N, n), rng.integers(0, N, n)
                return np.where(cv[a] <= cv[b], a, b)

            P1, P2 = self.pbest_x[tournament()], self.pbest_x[tournament()]
        else:
            if len(self.archive) < 2:
                return x, v
            P1 = self.archive.X[self.archive.select_leaders(rng, n)]
            P2 = self.archive.X[self.archive.select_leaders(rng, n)]
        C1, C2 = sbx_crossover(P1, P2, p.xl, p.xu, rng, eta=self.settings.recombination_eta)
        child = np.where(rng.random((n, 1)) < 0.5, C1, C2)
        child = polynomial_mutation(child, p.xl, p.xu, rng, eta=self.settings.mutation_eta)
        x = x.copy()
        v = v.copy()
        x[rows] = child
        v[rows] = 0.0  # a child has no motion history, like a particle after an opposition jump
        self.n_recombined += n
        return x, v

    def _update_pool(self, X: FloatArray, cv: FloatArray) -> None:
        """Keep the ``feasibility_pool`` least violated distinct points evaluated so far."""
        ok = np.isfinite(cv)
        Xp = np.concatenate([self._pool_x, X[ok]])
        cp = np.concatenate([self._pool_c, cv[ok]])
        _, first = np.unique(Xp, axis=0, return_index=True)
        first = np.sort(first)
        Xp, cp = Xp[first], cp[first]
        keep = np.argsort(cp, kind="stable")[: self.params.feasibility_pool]
        self._pool_x, self._pool_c = Xp[keep], cp[keep]

    def _r(self, N: int, d: int) -> tuple[FloatArray, FloatArray]:
        """r1, r2 ~ U[0, 1]: per particle and dimension (True), per particle (False), or, for a share q in [0, 1],
        per dimension for each particle with probability q in this move and per particle otherwise."""
        rng = self.rng
        q = self.params.r_per_dimension
        if q is True or q is False:
            shape = (N, d) if q else (N, 1)
            return rng.random(shape), rng.random(shape)
        per_dim = rng.random((N, 1)) < float(q)
        r1 = np.where(per_dim, rng.random((N, d)), rng.random((N, 1)))
        r2 = np.where(per_dim, rng.random((N, d)), rng.random((N, 1)))
        return r1, r2

    def _chi(self, phi: FloatArray) -> FloatArray:
        """Constriction per particle: Clerc's |chi|, jMetal's signed chi, or (``decay``) signed with probability
        1 - t / T (t evaluations so far of a budget T), so that the sign flips explore early and fade out."""
        mode = self.settings.signed_constriction
        if mode == "decay":
            h = self.settings.signed_hold
            frac = min(1.0, (1.0 - self.nfc / self._max_nfc) / (1.0 - h)) if self._max_nfc else 0.5
            signed = self.rng.random(phi.shape) < frac
            return np.where(signed, constriction_factor(phi, True), constriction_factor(phi, False))
        return constriction_factor(phi, bool(mode))

    # -- tell -------------------------------------------------------------------------------------------------
    def _tell(self, X: FloatArray, F: FloatArray, G: FloatArray, cv: FloatArray) -> None:
        self.nfc += X.shape[0]
        self.archive.update(X, F, G, cv)
        if self.params.feasibility_pool > 0 and self.params.feasibility_first and not np.any(self.archive.cv == 0):
            self._update_pool(X, cv)
        if self._eps_on and self.phase is not Phase.INIT:
            self._update_epsilon(X, F, G, cv)
        if self.phase is Phase.INIT:
            self._tell_init(X, F, G, cv)
        elif self.phase is Phase.MOVE:
            self._tell_move(X, F, G, cv)
        else:
            self._tell_oppose(X, F, G, cv)

    def _tell_init(self, X: FloatArray, F: FloatArray, G: FloatArray, cv: FloatArray) -> None:
        p = self.problem
        assert p is not None
        N = self.settings.swarm_size
        k = X.shape[0]
        finite = np.isfinite(cv)
        if self._first_init:
            n_seed = min(len(self._seeds), k)
            is_seed = np.arange(k) < n_seed
        else:
            is_seed = np.zeros(k, dtype=bool)
            self._screen_left -= k
            self.n_screen_evals += k
        mask = p.screen(F, G) if self.settings.domain_init else None
        if self._screening is None:
            self._screening = mask is not None
        if mask is None:
            ok = np.ones(k, dtype=bool)
        else:
            mask = np.asarray(mask, dtype=bool).reshape(-1)
            if mask.shape != (k,):
                raise ValueError(f"screen must return a boolean mask of shape ({k},), got {mask.shape}")
            # Seeds are trusted domain knowledge: kept even if the screen rejects them. NaN rows never pass.
            ok = is_seed | (mask & finite)
        self._first_init = False
        self._pool_X = np.concatenate([self._pool_X, X])
        self._pool_F = np.concatenate([self._pool_F, F])
        self._pool_G = np.concatenate([self._pool_G, G])
        self._pool_cv = np.concatenate([self._pool_cv, cv])
        self._pool_ok = np.concatenate([self._pool_ok, ok])
        n_ok = int(self._pool_ok.sum())
        if n_ok >= N or not self._screening or self._screen_left <= 0:
            self._finish_init()

    def _finish_init(self) -> None:
        N = self.settings.swarm_size
        acc = np.flatnonzero(self._pool_ok)[:N]
        rest = np.flatnonzero(~self._pool_ok)
        if len(acc) < N and len(rest):
            # Too few screened-in points: fill with the best rejected ones (already evaluated, so free).
            order, _, _ = rank_crowding_order(self._pool_F[rest], self._pool_cv[rest])
            acc = np.concatenate([acc, rest[order[: N - len(acc)]]])
        # With fewer evaluated points than particles (tiny budgets), the swarm is smaller; it cannot grow later.
        idx = np.sort(acc)
        self.x = self._pool_X[idx].copy()
        self.f = self._pool_F[idx].copy()
        self.g = self._pool_G[idx].copy()
        self.cv = self._pool_cv[idx].copy()
        self.v = np.zeros_like(self.x)  # Algorithm 1, line 3
        self.pbest_x = self.x.copy()
        self.pbest_f = self.f.copy()
        self.pbest_g = self.g.copy()
        self.pbest_cv = self.cv.copy()
        self.pbest_valid = np.isfinite(self.cv)
        self.phase = Phase.MOVE
        if self._eps_on:
            finite = np.sort(self.cv[np.isfinite(self.cv)])
            k = max(1, int(np.ceil(self.settings.epsilon_theta * len(self.cv))))
            self._eps0 = float(finite[min(k, len(finite)) - 1]) if len(finite) else 0.0
            self._update_epsilon(self.x, self.f, self.g, self.cv)
        del self._pool_X, self._pool_F, self._pool_G, self._pool_cv, self._pool_ok

    def _update_pbest(self, idx: NDArray[np.intp], F: FloatArray, G: FloatArray, cv: FloatArray) -> None:
        """pbest takes the new point unless the old pbest constraint-dominates it; NaN/inf points never enter."""
        new_ok = np.isfinite(cv)
        keep_old = self.pbest_valid[idx] & dominates(self.pbest_f[idx], self._eps(self.pbest_cv[idx]), F, self._eps(cv))
        take = new_ok & ~keep_old
        t = idx[take]
        self.pbest_x[t] = self.x[t]
        self.pbest_f[t] = F[take]
        self.pbest_g[t] = G[take]
        self.pbest_cv[t] = cv[take]
        self.pbest_valid[t] = True

    def _tell_move(self, X: FloatArray, F: FloatArray, G: FloatArray, cv: FloatArray) -> None:
        k = X.shape[0]
        idx = np.arange(k)
        # Particles beyond k were not evaluated (budget exhausted): they stay where they were.
        self.x[:k] = X
        self.v[:k] = self._next_v[:k]
        self.f[:k] = F
        self.g[:k] = G
        self.cv[:k] = cv
        self._update_pbest(idx, F, G, cv)
        self.n_iter += 1
        s = self.settings
        if s.opposition and self.n_op > 0 and self.rng.random() > s.jcr:
            self._prepare_opposition()

    def _prepare_opposition(self) -> None:
        p = self.problem
        assert p is not None
        s = self.settings
        n_op = min(self.n_op, len(self.x))
        self._opp_idx = worst_indices(self.f, self._eps(self.cv), n_op)
        lo, hi = opposition_box(self.x, p.xl, p.xu, s.opposition_bounds)
        self._opp_x = opposite(self.x[self._opp_idx], lo, hi)
        self.phase = Phase.OPPOSE

    def _tell_oppose(self, X: FloatArray, F: FloatArray, G: FloatArray, cv: FloatArray) -> None:
        k = X.shape[0]
        self.n_opposition_evals += k
        self.n_opposition_steps += 1
        self.phase = Phase.MOVE
        src = self._opp_idx[:k]
        if self.settings.opposition_mode is OppositionMode.REPLACE:
            slots = src
            take = np.arange(k)
        else:
            N = len(self.x)
            Fp = np.concatenate([self.f, F])
            cp = self._eps(np.concatenate([self.cv, cv]))
            order, _, _ = rank_crowding_order(Fp, cp)
            pos = np.empty(len(order), dtype=np.intp)
            pos[order] = np.arange(len(order))
            survivors = order[:N]
            winners = survivors[survivors >= N]
            losers = np.setdiff1d(np.arange(N), survivors)
            # The best surviving opposite takes the slot of the worst eliminated particle, and so on.
            slots = losers[np.argsort(-pos[losers], kind="stable")]
            take = winners[np.argsort(pos[winners], kind="stable")] - N
        if len(slots) == 0:
            return
        self.x[slots] = X[take]
        self.f[slots] = F[take]
        self.g[slots] = G[take]
        self.cv[slots] = cv[take]
        # A reflected particle has no motion history to keep.
        self.v[slots] = 0.0
        self._update_pbest(np.asarray(slots, dtype=np.intp), F[take], G[take], cv[take])

    # -- epsilon-level constraint handling (Takahama & Sakai 2006) --------------------------------------------
    def _eps(self, cv: FloatArray) -> FloatArray:
        """Violations with everything <= epsilon counted as feasible (0); the identity while epsilon is 0."""
        if self.epsilon <= 0.0:
            return cv
        return np.where(cv <= self.epsilon, 0.0, cv)

    def _update_epsilon(self, X: FloatArray, F: FloatArray, G: FloatArray, cv: FloatArray) -> None:
        """eps(t) = eps0 (1 - t / T_c)^cp for t < T_c, then 0; the leader archive is rebuilt under the new level."""
        p = self.problem
        assert p is not None and self._max_nfc is not None
        s = self.settings
        tc = s.epsilon_until * self._max_nfc
        self.epsilon = self._eps0 * max(0.0, 1.0 - self.nfc / tc) ** s.epsilon_cp if self.nfc < tc else 0.0
        if self.epsilon <= 0.0:
            self.leader_archive = None
            return
        old = self.leader_archive
        lead = Archive(self.archive.capacity, p.n_var, p.n_obj, p.n_constr, s.archive_truncation, s.leader_alpha)
        if old is not None and len(old):
            X = np.concatenate([old.X, X])
            F = np.concatenate([old.F, F])
            G = np.concatenate([old.G, G])
            cv = np.concatenate([p.total_violation(old.F, old.G), cv])
        lead.update(X, F, G, self._eps(cv))
        self.leader_archive = lead

    # -- results ----------------------------------------------------------------------------------------------
    def result_set(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        return self.archive.X.copy(), self.archive.F.copy(), self.archive.G.copy()

    @property
    def archive_size(self) -> int:
        return len(self.archive)

    # -- extra state, for tests and reports -------------------------------------------------------------------
    @property
    def swarm_size(self) -> int:
        return int(self.x.shape[0])

    def __repr__(self) -> str:
        return f"{self.name}({self.settings})"
