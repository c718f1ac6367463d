"""A genetic search over the genomes of :mod:`catalog.synthesis.genome`.

The population is scored by :func:`catalog.synthesis.search.evaluate` (the
distance to the requirement), shared by topology class so that it spreads over
classes (niching: an individual's score grows with the number of others of its
class), and renewed each generation by tournament selection, crossover of the
legs' codes and mutation of the genes:

- a joint's type (R to P or back, within the requirement's types and at most
  :data:`~catalog.synthesis.genome.MAX_PRISMATIC` prismatic joints), the pairs it
  belongs to kept where they still mean something and drawn again where not;
- a pair's relation (intersection and orientation of two consecutive axes:
  making them parallel, perpendicular, intersecting or general);
- a joint added or removed at the platform end, within the joints per leg;
- the geometry drawn within the code (its seed), the leg's offset, the actuated
  joint (where the requirement lets it move);
- the leg's geometry moved, its axes then kept explicitly and its code read off
  them (:mod:`catalog.synthesis.nature`): a joint's nature ``w`` stepped
  continuously, the paper's channel from revolute to prismatic and back that
  keeps the rest of the leg where it was, or the leg put at other joint values,
  which keeps its characteristic constraints.

Crossover takes the first joints of one parent's code and the rest of the
other's. Each generation also evaluates coupled variants of legs
(:mod:`catalog.synthesis.sweep`): of the legs of the designs found valid, and,
for a requirement of three translations, of legs that pass the leg screen of
:mod:`catalog.synthesis.legs` (drawn as structure synthesis lists legs, or
mutated from legs that passed it; screened by the executor, as the designs are
evaluated). Every evaluation that meets the requirement
is kept, one per topology class, as in the random search; a run is a function of
the requirement, the seed and the number of evaluations.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from catalog.errors import ManipcatError
from catalog.kinematics.motion import MobilityOptions
from catalog.parallel import Executor
from catalog.synthesis.genome import (
    DEFAULT_LEG_JOINTS,
    MAX_PRISMATIC,
    RADIUS,
    Genome,
    aligned_joint,
    allowed_types,
    concurrent_pairs,
    random_coupling,
    random_genome,
)
from catalog.synthesis.legs import draw_leg, screen_task, screens
from catalog.synthesis.nature import LegAxes, drawn_axes, moved, nature_step
from catalog.synthesis.requirement import Requirement
from catalog.synthesis.search import Evaluation, Run, SearchResult
from catalog.synthesis.sweep import CouplingSweep, leg_of
from catalog.topology.serial_code import SerialCode, pair_options

__all__ = ["GeneticOptions", "crossover", "genetic_search", "mutate"]

Pair = tuple[int, int]


@dataclass(frozen=True)
class GeneticOptions:
    """The genetic search's sizes and rates: ``population`` genomes a generation,
    ``tournament`` drawn for each parent, the ``elite`` best kept as they are,
    ``crossover`` the chance of a child from two parents, ``mutation`` the chance
    of each kind of mutation, ``share`` the score added per other individual of the
    same topology class, ``immigrants`` the genomes drawn afresh each generation in
    place of bred ones (they keep the search looking where the population is not),
    ``sweep`` the coupled variants of legs evaluated a generation besides the
    children (:func:`catalog.synthesis.sweep.coupling_variants`; 0: none),
    ``screen`` the legs drawn a generation for the leg screen
    (:func:`catalog.synthesis.legs.carries_translations`; 0: none), whose
    couplings are swept when they pass it, ``move`` the chance that a mutation
    moves the leg's geometry (a joint's nature stepped, or the leg put at other
    joint values) in place of changing its code."""

    population: int = 32
    tournament: int = 3
    elite: int = 2
    crossover: float = 0.5
    mutation: float = 0.3
    share: float = 0.5
    immigrants: int = 8
    sweep: int = 64
    screen: int = 32
    move: float = 0.2


def _parts(code: SerialCode) -> tuple[list[bool], list[Pair], set[int], set[int]]:
    """Joint types, pairs, and the 0-based members of the concurrent and parallel sets."""
    revolute = [code.is_revolute(i) for i in range(1, code.n + 1)]
    pairs = [(int(code.intersects(i)), code.orientation_bits(i)) for i in range(2, code.n + 1)]
    concurrent = {i - 1 for i in code.concurrent()}
    return revolute, pairs, concurrent, {i - 1 for i in code.parallel()}


def _code(
    rng: np.random.Generator,
    revolute: list[bool],
    pairs: list[Pair],
    concurrent: set[int] | None = None,
    parallel: set[int] | None = None,
) -> SerialCode:
    """The code of these joint types, pairs and sets: each pair that means nothing
    for its two joint types drawn again among those that do, a set kept when two or
    more of its members are still there (revolute ones for a concurrent set), the
    pairs inside a concurrent set made to meet."""
    n = len(revolute)
    fixed: list[Pair] = []
    for k in range(1, n):
        options = pair_options(revolute[k - 1], revolute[k])
        pair = pairs[k - 1] if k - 1 < len(pairs) else None
        if pair not in options:
            pair = options[int(rng.integers(0, len(options)))]
        fixed.append(pair)
    x0 = sum(1 << k for k, r in enumerate(revolute) if r)
    x1 = sum(bit << k for k, (bit, _) in enumerate(fixed))
    x2 = sum(o << (2 * k) for k, (_, o) in enumerate(fixed))
    meet = {k for k in concurrent or set() if k < n and revolute[k]}
    x3 = sum(1 << k for k in meet) if len(meet) >= 2 else 0
    if x3:
        x1, x2 = concurrent_pairs(n, x1, x2, meet)
    kept = {k for k in parallel or set() if k < n}
    x4 = sum(1 << k for k in kept) if len(kept) >= 2 else 0
    return SerialCode(n, x0, x1, x2, x3, x4)


def _types_ok(revolute: list[bool], types: frozenset[str]) -> bool:
    prismatic = len(revolute) - sum(revolute)
    return (
        prismatic <= MAX_PRISMATIC
        and (prismatic == 0 or "P" in types)
        and (prismatic == len(revolute) or "R" in types)
    )


def _moved_leg(
    rng: np.random.Generator, genome: Genome, requirement: Requirement
) -> tuple[LegAxes, SerialCode] | None:
    """The genome's leg with its geometry moved, its relations kept where they are
    characteristic (:mod:`catalog.synthesis.nature`), and the code read off it:
    half the time one joint's nature ``w`` stepped (a revolute axis moved off along
    its perpendicular from the origin, prismatic past
    :data:`~catalog.synthesis.nature.FAR` reaches, or a prismatic joint made a far
    revolute one), else the leg put at other joint values (:data:`MOVE` radians, or
    reaches for a P joint, of spread). None when the leg cannot be drawn, a joint's
    nature has no finite value, or the moved leg has no complete code within the
    requirement's joint types."""
    try:
        axes = genome.axes or drawn_axes(genome.code, genome.seed)
    except ManipcatError:
        return None
    if rng.random() < 0.5:
        try:
            moved_axes = nature_step(rng, axes, int(rng.integers(0, axes.n)))
        except ValueError:  # a revolute axis through the leg frame's origin
            return None
    else:
        spread = np.array([MOVE if t == "R" else MOVE * axes.reach() for t in axes.types])
        moved_axes = moved(axes, rng.normal(0.0, 1.0, axes.n) * spread)
    code = moved_axes.code()
    if code is None or not _types_ok(
        [t == "R" for t in moved_axes.types], allowed_types(requirement)
    ):
        return None
    return moved_axes, code


#: the spread of the joint values (radians) a leg is moved by in :func:`_moved_leg`
MOVE = 0.5


def mutate(
    rng: np.random.Generator,
    genome: Genome,
    requirement: Requirement,
    rate: float,
    move: float = 0.0,
) -> Genome:
    """``genome`` with each kind of mutation applied with chance ``rate`` (at least
    one); with chance ``move`` the leg's geometry is moved (:func:`_moved_leg`:
    its axes kept explicitly, its code read off them) instead of its code
    changed. A change of the code, or of the geometry seed, draws the leg again."""
    types = allowed_types(requirement)
    low, high = requirement.leg_joints or DEFAULT_LEG_JOINTS
    while True:
        revolute, pairs, concurrent, parallel = _parts(genome.code)
        seed, radius, actuated = genome.seed, genome.radius, genome.actuated
        aligned, joint = genome.aligned, genome.aligned_joint
        coupling, own = genome.coupling, genome.own_geometry
        changed = drawn = False  # drawn: the leg's code or seed changed
        found = _moved_leg(rng, genome, requirement) if rng.random() < move else None
        axes, moved_code = found if found is not None else (None, None)
        if axes is None:
            if rng.random() < rate and len(types) > 1:
                k = int(rng.integers(0, len(revolute)))
                flipped = revolute.copy()
                flipped[k] = not flipped[k]
                if _types_ok(flipped, types):
                    revolute, drawn = flipped, True
            if rng.random() < rate and pairs:
                k = int(rng.integers(0, len(pairs)))
                options = pair_options(revolute[k], revolute[k + 1])
                pairs[k] = options[int(rng.integers(0, len(options)))]
                drawn = True
            if rng.random() < rate:
                if len(revolute) < high and rng.random() < 0.5:
                    added = [*revolute, "R" in types]
                    if _types_ok(added, types):
                        revolute, pairs, drawn = added, [*pairs, (0, 2)], True
                elif len(revolute) > low:
                    revolute, pairs, drawn = revolute[:-1], pairs[:-1], True
            if rng.random() < rate:
                seed, drawn = int(rng.integers(0, 2**31)), True
        if rng.random() < rate:
            radius, changed = float(rng.uniform(*RADIUS)), True
        if rng.random() < rate and requirement.actuator_placement != "base":
            actuated, changed = int(rng.integers(0, len(revolute))), True
        if rng.random() < rate:
            aligned, changed = not aligned, True
        if rng.random() < rate:  # another joint turned onto the axis
            joint, changed = aligned_joint(rng, len(revolute)), True
        if rng.random() < rate:  # each leg drawn its own way, or copies of one
            own, changed = not own, True
        if rng.random() < rate:  # coupled by ParRobLib's methods or not, or coupled anew
            coupling = (
                random_coupling(rng, requirement)
                if coupling is None or rng.random() < 0.5
                else None
            )
            changed = True
        if coupling is not None and rng.random() < rate:  # one coupling gene drawn again
            gene = random_coupling(rng, requirement)
            part = ("base", "platform", "turn")[int(rng.integers(0, 3))]
            coupling = replace(coupling, **{part: getattr(gene, part)})
            changed = True
        if axes is None and rng.random() < rate:  # a concurrent set made, changed or undone
            concurrent = {k for k in range(len(revolute)) if revolute[k] and rng.random() < 0.6}
            drawn = True
        if axes is None and rng.random() < rate:  # a parallel set made, changed or undone
            parallel = {k for k in range(len(revolute)) if rng.random() < 0.4}
            drawn = True
        if moved_code is not None:
            code = moved_code
        elif drawn:
            code = _code(rng, revolute, pairs, concurrent, parallel)
        elif changed:
            code, axes = genome.code, genome.axes
            if own:
                axes = None  # each leg drawn its own way from the code and the seed
        else:
            continue
        return replace(
            genome,
            code=code,
            seed=seed,
            radius=radius,
            actuated=min(actuated, code.n - 1),
            aligned=aligned,
            aligned_joint=min(joint, code.n - 1),
            centred=bool(code.x3),
            coupling=coupling,
            own_geometry=own and axes is None,
            axes=axes,
        )


def crossover(rng: np.random.Generator, a: Genome, b: Genome, requirement: Requirement) -> Genome:
    """The first joints of ``a``'s leg and the rest of ``b``'s (cut at a joint drawn
    at random), ``a``'s geometry seed and offset; the pair at the cut is kept when
    it still means something. Falls back to ``a`` when the types would not do."""
    ra, pa, ca, la = _parts(a.code)
    rb, pb, cb, lb = _parts(b.code)
    cut = int(rng.integers(1, max(len(ra), len(rb))))
    revolute = (ra[:cut] + rb[cut:]) if cut < len(rb) else ra[:cut]
    pairs = (pa[: cut - 1] + pb[cut - 1 :]) if cut < len(rb) else pa[: cut - 1]
    low, high = requirement.leg_joints or DEFAULT_LEG_JOINTS
    if not low <= len(revolute) <= high or not _types_ok(revolute, allowed_types(requirement)):
        return a
    concurrent = {k for k in ca if k < cut} | {k for k in cb if k >= cut}
    parallel = {k for k in la if k < cut} | {k for k in lb if k >= cut}
    code = _code(rng, revolute, pairs, concurrent, parallel)
    return replace(
        a,
        code=code,
        axes=None,
        actuated=min(a.actuated, code.n - 1),
        aligned_joint=min(a.aligned_joint, code.n - 1),
        centred=bool(code.x3),
    )


@dataclass
class _Yields:
    """The new topology classes that the bred genomes and the coupled variants have
    found, and how many of each were evaluated: the sweep takes its full share of
    a generation while it finds new classes at least as often as breeding does
    (one new class in ten evaluations assumed of each before any is seen), a
    quarter of it otherwise (a requirement whose coupled legs seldom meet it)."""

    bred: list[int] = field(default_factory=lambda: [0, 0])
    swept: list[int] = field(default_factory=lambda: [0, 0])

    def count(self, scored: list[Evaluation], bred: int, new: list[Evaluation]) -> None:
        """Tally ``scored``, its first ``bred`` bred and the rest coupled variants;
        ``new`` are those of them the run kept as the first of their class."""
        first = {id(e) for e in new}
        for k, e in enumerate(scored):
            tally = self.bred if k < bred else self.swept
            tally[1] += 1
            tally[0] += id(e) in first

    def sweep_pays(self) -> bool:
        def rate(tally: list[int]) -> float:
            return (tally[0] + 1) / (tally[1] + 10)

        return rate(self.swept) >= rate(self.bred)


def _tournament(rng: np.random.Generator, scores: list[float], size: int) -> int:
    """The index of the best (lowest score, then first) of ``size`` drawn at random."""
    drawn = [int(i) for i in rng.integers(0, len(scores), size)]
    return min(drawn, key=lambda i: (scores[i], i))


def genetic_search(
    requirement: Requirement,
    evaluations: int | None,
    seed: int,
    options: MobilityOptions | None = None,
    *,
    budget: float | None = None,
    progress: Callable[[SearchResult], None] | None = None,
    genetic: GeneticOptions | None = None,
    executor: Executor | None = None,
) -> SearchResult:
    """The genetic search until ``evaluations`` are done or ``budget`` seconds have
    passed (one of them is needed); what it found, as :func:`random_search` gives it.
    Each generation's children are bred from the one before, then evaluated as one
    batch by ``executor``."""
    ga = genetic or GeneticOptions()
    run = Run(requirement, evaluations, options, budget, progress, executor)
    rng = np.random.default_rng(seed)
    sweep = CouplingSweep(requirement)
    screening = ga.screen > 0 and ga.sweep > 0 and screens(requirement)
    passed: dict[int, list[Genome]] = {}  # the legs the screen passed, by prismatic joints

    def sweep_valid(scored: list[Evaluation]) -> None:
        """Queue each valid leg for the sweep."""
        for e in scored:
            if e.distance == 0.0:
                sweep.add(e.genome)

    def screen_legs() -> None:
        """Screen ``ga.screen`` legs (every other one a mutant of a leg passed before,
        of the fewest prismatic joints, the others drawn as structure synthesis
        lists legs) and queue those the screen passes: legs that pass lie near one
        another (an intersection or a direction group apart)."""
        drawn: dict[tuple[int, ...], Genome] = {}
        for k in range(ga.screen):
            if passed and k % 2:
                parents = passed[min(passed)]
                parent = parents[int(rng.integers(0, len(parents)))]
                genome = mutate(rng, parent, requirement, ga.mutation, ga.move)
            else:
                genome = draw_leg(rng, requirement)
            if genome not in sweep:
                drawn.setdefault(leg_of(genome), genome)
        tasks = [(g.code, g.seed, requirement, g.actuated, g.axes) for g in drawn.values()]
        results = run.executor.map(screen_task, tasks)
        for genome, ok in zip(drawn.values(), results, strict=True):
            if ok:
                passed.setdefault(genome.code.prismatic, []).append(genome)
                sweep.add(genome)

    yields = _Yields()
    first = [random_genome(rng, requirement) for _ in range(run.room(ga.population))]
    population = run.score_all(first)
    yields.count(population, len(population), run.result.found)
    sweep_valid(population)
    generation = 0
    while not run.done() and population:
        generation += 1
        classes = Counter(e.topology_key for e in population)
        shared = [
            e.distance + ga.share * (classes[e.topology_key] - 1 if e.topology_key else 0)
            for e in population
        ]
        ranked = sorted(range(len(population)), key=lambda i: (shared[i], i))
        elite = [population[i] for i in ranked[: ga.elite]]
        bred: list[Genome] = []
        room = run.room(ga.population - len(elite))
        for _ in range(room - min(ga.immigrants, room)):
            parent = population[_tournament(rng, shared, ga.tournament)].genome
            if rng.random() < ga.crossover:
                other = population[_tournament(rng, shared, ga.tournament)].genome
                parent = crossover(rng, parent, other, requirement)
            bred.append(mutate(rng, parent, requirement, ga.mutation, ga.move))
        bred += [random_genome(rng, requirement) for _ in range(room - len(bred))]
        if screening:
            screen_legs()
        variants = sweep.take(ga.sweep if yields.sweep_pays() else ga.sweep // 4)
        known = run.result.classes
        scored = run.score_all(bred + variants, generation)
        sweep.report(scored[len(bred) :])
        yields.count(scored, len(bred), run.result.found[known:])
        sweep_valid(scored)
        population = elite + scored[: len(bred)]
    return run.result
