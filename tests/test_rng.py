"""datlan.rng: the derivation of every generator, pinned by known answers, and its properties.

Every artifact's reproducibility rests on ``make_rng``: the numbers below were computed once
(numpy 2.4.6, PCG64 through ``default_rng``) and are written here as literals, so that any change
of the derivation (the hash, the key layout, the bit generator) fails this file before it
silently changes every result of the pipeline.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from datlan.rng import make_rng, stable_hash

U32 = 2**32


def test_stable_hash_known_values():
    # blake2b with an 8-byte digest, read little-endian, shifted to 63 bits
    assert stable_hash("env") == 1712953096886478076
    assert stable_hash("explore") == 1325275468885191568
    assert 0 <= stable_hash("") < 2**63


def test_first_draws_known_answers():
    assert make_rng(0).integers(0, U32, 3).tolist() == [3653403231, 2735729615, 2195314465]
    assert make_rng(3, "explore", "env1").integers(0, U32, 3).tolist() == [3892301559, 1278100449, 209628009]
    assert make_rng(3, "explore", "env1").random(2).tolist() == [0.29758095040597177, 0.02028174024280338]
    assert make_rng(7, "gsl", "classic", "eval").integers(0, U32, 3).tolist() == [1473419708, 2346522160, 1192327091]


def test_integer_names_enter_the_key_as_they_are():
    # an int name is used as it is, a str name by its stable_hash: 2 and "2" are different consumers
    assert make_rng(3, "explore", 2).integers(0, U32, 3).tolist() == [3449622187, 1514293901, 1006126026]
    assert make_rng(3, "explore", "2").integers(0, U32, 3).tolist() == [3207220652, 688562792, 2859390040]
    same = make_rng(3, stable_hash("explore"), stable_hash("env1")).integers(0, U32, 3)
    assert same.tolist() == make_rng(3, "explore", "env1").integers(0, U32, 3).tolist()


def _draws(seed, *names):
    return make_rng(seed, *names).integers(0, U32, 4).tolist()


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**31), st.text(min_size=1, max_size=8), st.text(min_size=1, max_size=8))
def test_streams_are_functions_of_seed_and_names(seed, a, b):
    # same arguments, same stream, in a fresh generator each time
    assert _draws(seed, a, b) == _draws(seed, a, b)
    # another seed is another stream
    assert _draws(seed, a, b) != _draws(seed + 1, a, b)
    # the order of the names matters: (phase, env) is not (env, phase)
    if a != b:
        assert _draws(seed, a, b) != _draws(seed, b, a)
        assert _draws(seed, a) != _draws(seed, b)
    # adding a name gives a new consumer, not the parent's stream
    assert _draws(seed, a, b) != _draws(seed, a)


def test_neighbouring_consumers_differ():
    names = [("explore", f"env{k}") for k in range(1, 6)] + [("gsl", "classic"), ("gsl", "classic", "eval")]
    draws = {tuple(_draws(0, *n)) for n in names}
    assert len(draws) == len(names)


def test_numpy_integer_seed_is_the_same_seed():
    assert _draws(np.int64(5), "a") == _draws(5, "a")


@pytest.mark.parametrize("seed", [-1, 1.5, "3", None])
def test_bad_seed_is_named(seed):
    with pytest.raises(ValueError, match=f"seed must be a non-negative integer, got {seed!r}"):
        make_rng(seed, "explore")
