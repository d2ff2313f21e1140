"""The one algorithm registry: every name builds, optimize and the campaigns read the same entries, and an old
name whose meaning changed is refused with the new one."""

import pytest

from rungait.experiments import VARIANTS, get_variant
from rungait.optim import OBLMOPSO, PSO, Algorithm
from rungait.optim.registry import ALGORITHMS, FAMILIES, RENAMED, Space, algorithm_names, get_algorithm


def test_the_campaigns_read_the_same_registry():
    assert VARIANTS is ALGORITHMS
    assert get_variant("oblpso") is ALGORITHMS["oblpso"]
    assert {a.family.value for a in ALGORITHMS.values()} <= set(FAMILIES)


@pytest.mark.parametrize("name", [n for n, a in ALGORITHMS.items() if not a.needs_pymoo])
def test_every_entry_builds(name):
    algo = ALGORITHMS[name].build()
    assert isinstance(algo, Algorithm)


def test_names_say_what_the_algorithm_is():
    assert ALGORITHMS["oblpso"].space is Space.SCALAR and ALGORITHMS["pso"].space is Space.SCALAR
    assert ALGORITHMS["oblmopso"].pareto and ALGORITHMS["mopso"].pareto
    assert type(ALGORITHMS["oblmopso"].build()) is OBLMOPSO and type(ALGORITHMS["mopso"].build()) is PSO
    assert not ALGORITHMS["pso"].build().settings.opposition


@pytest.mark.parametrize(("where", "old"), list(RENAMED))
def test_a_renamed_name_is_refused_with_the_new_one(where, old):
    new = RENAMED[where, old]
    with pytest.raises(ValueError, match=f"renamed to {new!r}"):
        get_algorithm(old, where=where)
    assert old not in algorithm_names(where) and new in algorithm_names(where)
    assert get_algorithm(old) is ALGORITHMS[old]  # elsewhere the name keeps its (campaign) meaning


def test_an_unknown_name_lists_the_choices():
    with pytest.raises(KeyError, match="choose from oblpso"):
        get_algorithm("nope")
