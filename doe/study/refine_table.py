"""The ``[refine]`` table: sequential refinement against the simulator (:mod:`doe.refine` runs it)."""

from __future__ import annotations

import math
from pathlib import Path

from doe.errors import StudyError, StudyWarning
from doe.grids import GRID_LEVELS, MAX_GRID_POINTS, grid_points, grid_size
from doe.study.schema import Factor, Refine
from doe.study.tables import read_limit_checks
from doe.toml_table import TomlTable as _Table


#: ``[refine] kind`` when left out and the model declares no maximum the study records
DEFAULT_REFINE_KIND = "gp"
#: memory the Gaussian processes of a refinement may hold at once [bytes]: ``doe run`` keeps to
#: 1 GiB, and the campaign, its imports and its tables take a few hundred MiB of it
GP_MEMORY = 640 * 2 ** 20


def gp_matrices(gps: int) -> int:
    """n x n float64 matrices a refinement round fitting ``gps`` Gaussian processes holds at its peak.

    Each component's Cholesky factor twice (the last round's surrogate is kept
    while the next is fitted), and for the component being fitted the kernel's
    temporaries and the leave-one-out statistics' identity and inverse: 2 gps + 4
    (``benchmarks/bench_refine_scale.py --memory`` measures it). Time no longer
    bounds the runs: the hyperparameters are optimised on at most
    ``surrogate.gp.HYPERPARAMETER_RUNS`` of them, and conditioning on n runs is one
    factorisation.
    """
    return 2 * gps + 4


def max_gp_training(gps: int) -> int:
    """Most training runs a refinement fitting ``gps`` Gaussian processes takes: :func:`gp_matrices`
    of them within :data:`GP_MEMORY`, and never more than one GP takes (``MAX_GP_POINTS``)."""
    from surrogate._schema import MAX_GP_POINTS

    return min(MAX_GP_POINTS, math.isqrt(GP_MEMORY // (8 * gp_matrices(gps))))


#: most training runs a refinement of one Gaussian process (``kind = "gp"``) takes; the maximum
#: of m GP components takes :func:`max_gp_training` (m)
MAX_GP_TRAINING = max_gp_training(1)
#: most fresh verification points ``[refine] verify`` takes
MAX_VERIFY = 10_000
#: most jumps of the limit ``[refine] verify_jumps`` checks (two points each)
MAX_VERIFY_JUMPS = 1_000


def read_refine(path: Path, top: _Table, factors: list[Factor], solve: str | None,
            fit: bool, backend=None, response: str | None = None,
            recorded: tuple = (), planned: int = 0) -> Refine | None:
    """The ``[refine]`` table, or None when the study has none."""
    if "refine" not in top.data:
        return None
    t = _Table(path, "refine", top.data["refine"],
               ("tolerance", "budget", "batch", "grid", "kind", "confidence", "components",
                "component_kind", "verify", "verify_jumps"))
    if solve is None:
        raise StudyError(path, "refine", "refinement needs [analysis] solve (the factor whose "
                                         "limit is refined)")
    if not fit:
        raise StudyError(path, "refine", "refinement needs [analysis] fit = true")
    tolerance = t.number("tolerance", 0.01)
    if not 0.0 < tolerance < 1.0:
        raise t.error("tolerance", f"expected a relative error in (0, 1), e.g. 0.01 for 1 %, "
                                   f"found {tolerance:g}")
    budget = t.int("budget", 200, minimum=0)
    batch = t.int("batch", 8, minimum=1)
    verify = t.int("verify", 25, minimum=0)
    if verify > MAX_VERIFY:
        raise t.error("verify", f"expected at most {MAX_VERIFY:,} fresh points (each is a root search "
                                f"of about 7 simulations), found {verify:,}")
    verify_jumps = t.int("verify_jumps", 6, minimum=0)
    if verify_jumps > MAX_VERIFY_JUMPS:
        raise t.error("verify_jumps", f"expected at most {MAX_VERIFY_JUMPS:,} jumps (two root searches "
                                      f"each), found {verify_jumps:,}")
    confidence = t.number("confidence", 0.95)
    if not 0.5 < confidence < 1.0:
        raise t.error("confidence", f"expected a level in (0.5, 1), e.g. 0.95, found {confidence:g}")
    kind, components, component_kind = _read_kind(t, backend, response, recorded)
    grid, levels = _read_grid(t, path, factors, solve)
    gp_like = kind == "gp" or (kind == "maximum" and component_kind == "gp")
    gps = len(components) if kind == "maximum" else 1
    n = planned + budget
    if gp_like and n > max_gp_training(gps):
        need = 8 * gp_matrices(gps) * n * n / 2 ** 30
        raise t.error("kind", f"{kind!r} fits {gps} Gaussian process{'es' if gps > 1 else ''} to every "
                              f"training run: {planned:,} design and validation runs + budget {budget:,} = "
                              f"{n:,}, more than {max_gp_training(gps):,} (their n x n matrices would take "
                              f"{need:.2f} GiB, a refinement's GPs at most {GP_MEMORY / 2 ** 30:.3g} GiB); "
                              "use a smaller design or budget, kind = \"quadratic\", or no [refine]")
    return Refine(tolerance=tolerance, budget=budget, batch=batch, grid=grid,
                  grid_levels=levels, kind=kind, confidence=confidence,
                  components=components, component_kind=component_kind, verify=verify,
                  verify_jumps=verify_jumps)


def _read_kind(t: _Table, backend, response: str | None, recorded: tuple) -> tuple[str, tuple, str]:
    """``kind``, ``components`` and ``component_kind``: by default the maximum of the model's
    declared components of ``response`` when the study records every one, else the default kind."""
    from surrogate.kinds import KINDS

    kinds = tuple(KINDS)
    declared = tuple(backend.maxima.get(response, ()))
    # the model's declared components, when the study records every one of them
    auto = declared if declared and all(c in recorded for c in declared) else ()
    default = "maximum" if auto else DEFAULT_REFINE_KIND
    kind = t.choice("kind", kinds, default)
    if auto and kind != "maximum":
        import warnings

        # one surrogate of the kinked maximum passes its checks at random points while missing the
        # narrow band along the ridge (docs/surrogate.md, "Which refinement reaches the tolerance")
        warnings.warn(
            f"{t.path}: [{t.key}] kind = \"{kind}\" fits {response}, the largest of {', '.join(declared)}, "
            "as one smooth surface: it cannot follow the ridge where they trade places, and its limit "
            "can be far off along it even when verified at random points; kind = \"maximum\" (the "
            "default here) follows the ridge", StudyWarning, stacklevel=2)
    components: tuple = ()
    component_kind = "gp"
    if kind == "maximum":
        raw_c = t.data.get("components", list(declared))
        if (not isinstance(raw_c, list) or len(raw_c) < 2
                or not all(isinstance(c, str) for c in raw_c)):
            raise t.error("components", "kind = \"maximum\" needs at least two component responses "
                                        f"whose maximum {response!r} is, found {raw_c!r}")
        unrecorded = [c for c in raw_c if c not in recorded]
        if unrecorded:
            raise t.error("components", f"{unrecorded[0]!r} is not a recorded response; add "
                                        f"[[responses]] name = {unrecorded[0]!r} (recorded: "
                                        f"{', '.join(recorded)})")
        if response in raw_c or len(set(raw_c)) != len(raw_c):
            raise t.error("components", f"components must be distinct responses other than "
                                        f"{response!r}, found {raw_c!r}")
        components = tuple(raw_c)
        component_kind = t.choice("component_kind", tuple(k for k in kinds if k != "maximum"), "gp")
    elif "components" in t.data or "component_kind" in t.data:
        key = "components" if "components" in t.data else "component_kind"
        raise t.error(key, f"only kind = \"maximum\" takes {key} (kind is {kind!r})")
    return kind, components, component_kind


def _read_grid(t: _Table, path: Path, factors: list[Factor], solve: str):
    """``grid``: level counts of the other factors (``(points, levels)``) or explicit points (``levels`` None)."""
    others = [f for f in factors if f.name != solve]
    if not others:
        raise StudyError(path, "refine", "refinement needs at least one factor besides "
                                         f"[analysis] solve = {solve!r}")
    raw = t.data.get("grid", GRID_LEVELS)
    bad = t.error("grid", f"expected a level count >= 2, one per other factor "
                          f"({', '.join(f.name for f in others)}), or an array of points, "
                          f"found {raw!r}")
    if isinstance(raw, bool):
        raise bad
    if isinstance(raw, int):
        raw = [raw] * len(others)
    if isinstance(raw, list) and raw and all(isinstance(x, int) and not isinstance(x, bool)
                                             for x in raw):
        if len(raw) != len(others) or any(x < 2 for x in raw):
            raise bad
        levels = tuple(raw)
        n = grid_size(others, levels)
        if n > MAX_GRID_POINTS:  # counted before a point is made: grid = 3000 is 9e6 points
            raise t.error("grid", f"{' x '.join(map(str, levels))} = {n:,} points, more than {MAX_GRID_POINTS:,} "
                                  "(each is a root search on the simulator); use fewer levels")
        grid = grid_points(others, levels)
    elif isinstance(raw, list) and raw:
        # explicit points, as [analysis] limit_checks takes them
        grid = read_limit_checks(t, factors, solve, name="grid")
        levels = None
    else:
        raise bad
    return grid, levels
