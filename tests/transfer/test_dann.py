"""DANN: domain adaptation on a shift the test builds, heterogeneous widths, determinism, saving."""

import json

import numpy as np
import pytest
import torch

from datlan.transfer.dann import DANN, DannConfig

# A shift that per-domain standardisation cannot undo: three clusters of unequal weight, the
# target rotated by 50 degrees. Source-only boundaries cut the rotated clusters; aligning the
# feature distributions puts them back.
CENTRES = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 2.0]])
WEIGHTS = [0.5, 0.3, 0.2]


def clusters(n, rng, angle_deg):
    y = rng.choice(len(CENTRES), size=n, p=WEIGHTS)
    x = CENTRES[y] + rng.normal(scale=0.5, size=(n, 2))
    a = np.deg2rad(angle_deg)
    rotation = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return x @ rotation.T, y


SHIFT_CONFIG = DannConfig(n_steps=800, mu_0=0.05, eval_every=50)


@pytest.mark.slow
def test_adversarial_branch_beats_source_only_on_a_domain_shift():
    dann_acc, base_acc, dann_dom, base_dom = [], [], [], []
    for seed in range(4):
        rng = np.random.default_rng([7, seed])
        xs, ys = clusters(200, rng, 0.0)
        xt, yt = clusters(200, rng, 50.0)
        for adversarial, acc, dom in ((True, dann_acc, dann_dom), (False, base_acc, base_dom)):
            cfg = DannConfig(**{**SHIFT_CONFIG.__dict__, "adversarial": adversarial})
            model = DANN(cfg).fit(xs, ys, xt, seed=seed)
            acc.append(np.mean(model.predict(xt, "target") == yt))
            dom.append(model.domain_accuracy(xs, xt))
    assert np.mean(dann_acc) > np.mean(base_acc) + 0.02, (dann_acc, base_acc)
    # Chance is 0.5 (balanced accuracy); the source-only features stay separable.
    assert abs(np.mean(dann_dom) - 0.5) < 0.1, dann_dom
    assert np.mean(base_dom) > np.mean(dann_dom) + 0.1, (base_dom, dann_dom)


def heterogeneous_samples(rng, n):
    """Source: 2-D state, 4 actions -> 2 + 4 x (2 + 1); target: 3-D state, 4 actions -> 3 + 4 x (3 + 1)."""
    source_state = rng.integers(0, 10, size=(n, 2)).astype(float)
    source_moves = np.array([[-1, 0], [1, 0], [0, -1], [0, 1]], float)
    source_x = np.hstack([source_state] + [np.c_[np.tile(m, (n, 1)), -np.ones(n)] for m in source_moves])
    source_y = (source_state[:, 0] >= 5) * 2 + (source_state[:, 1] >= 5)   # four "rooms"
    target_state = np.c_[rng.integers(0, 12, size=(n, 2)), rng.integers(0, 4, n)].astype(float)
    heading = np.array([[-1, 0], [0, 1], [1, 0], [0, -1]], float)[target_state[:, 2].astype(int)]
    effects = [np.c_[heading, np.zeros(n), -np.ones(n)], np.c_[-heading, np.zeros(n), -np.ones(n)],
               np.c_[np.zeros((n, 2)), -np.ones(n), -np.ones(n)], np.c_[np.zeros((n, 2)), np.ones(n), -np.ones(n)]]
    target_x = np.hstack([target_state] + effects)
    return source_x, source_y, target_x


def test_heterogeneous_widths_train_and_predict():
    rng = np.random.default_rng(3)
    source_x, source_y, target_x = heterogeneous_samples(rng, 150)
    assert source_x.shape[1] == 14 and target_x.shape[1] == 19
    model = DANN(DannConfig(n_steps=150, eval_every=50, mu_0=0.05)).fit(source_x, source_y, target_x, seed=1)
    assert not model.network_.tied
    labels = model.predict(target_x, "target")
    assert labels.shape == (150,) and set(labels) <= set(source_y)
    assert np.mean(model.predict(source_x, "source") == source_y) > 0.7
    proba = model.predict_proba(target_x, "target")
    assert proba.shape == (150, 4) and np.allclose(proba.sum(1), 1.0)
    assert model.embed(target_x, "target").shape == model.embed(source_x, "source")[:150].shape
    with pytest.raises(ValueError, match="width 19"):
        model.predict(source_x, "target")


def small_problem():
    rng = np.random.default_rng(11)
    xs, ys = clusters(120, rng, 0.0)
    xt, _ = clusters(100, rng, 30.0)
    return xs, np.array([3, 7, 9])[ys], xt


def test_same_seed_same_weights_and_predictions():
    xs, ys, xt = small_problem()
    cfg = DannConfig(n_steps=120, eval_every=40)
    a = DANN(cfg).fit(xs, ys, xt, seed=5)
    b = DANN(cfg).fit(xs, ys, xt, seed=5)
    c = DANN(cfg).fit(xs, ys, xt, seed=6)
    sa, sb, sc = a.state_dict(), b.state_dict(), c.state_dict()
    assert sa.keys() == sb.keys()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    assert not all(torch.equal(sa[k], sc[k]) for k in sa)
    assert np.array_equal(a.predict(xt, "target"), b.predict(xt, "target"))
    assert np.array_equal(a.embed(xt, "target"), b.embed(xt, "target"))
    assert a.history_.keys() == b.history_.keys()
    assert all(np.array_equal(a.history_[k], b.history_[k], equal_nan=True) for k in a.history_)


def test_determinism_does_not_depend_on_the_thread_count():
    xs, ys, xt = small_problem()
    cfg = DannConfig(n_steps=60, eval_every=30)
    threads = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        one = DANN(cfg).fit(xs, ys, xt, seed=2).state_dict()
    finally:
        torch.set_num_threads(threads)
    many = DANN(cfg).fit(xs, ys, xt, seed=2).state_dict()
    assert all(torch.equal(one[k], many[k]) for k in one)


def test_labels_keep_their_ids_and_state_round_trips():
    xs, ys, xt = small_problem()
    model = DANN(DannConfig(n_steps=80, eval_every=40)).fit(xs, ys, xt, seed=0)
    assert model.classes_.tolist() == [3, 7, 9]
    meta = json.loads(json.dumps(model.config_dict()))
    state = {k: v.clone() for k, v in model.state_dict().items()}
    rebuilt = DANN.from_state(state, meta)
    assert np.array_equal(rebuilt.predict(xt, "target"), model.predict(xt, "target"))
    assert np.array_equal(rebuilt.embed(xs, "source"), model.embed(xs, "source"))
    assert rebuilt.domain_accuracy(xs, xt) == model.domain_accuracy(xs, xt)


def test_history_and_selection():
    xs, ys, xt = small_problem()
    last = DANN(DannConfig(n_steps=90, eval_every=30, selection="last")).fit(xs, ys, xt, seed=0)
    assert last.selected_step_ == 90
    assert last.history_["step"].tolist() == [30, 60, 90]
    assert np.allclose(last.history_["progress"], [1 / 3, 2 / 3, 1.0])
    best = DANN(DannConfig(n_steps=90, eval_every=30)).fit(xs, ys, xt, seed=0)
    h = best.history_
    chosen = h["step"].tolist().index(best.selected_step_)
    assert h["source_val_accuracy"][chosen] == h["source_val_accuracy"].max()
    assert chosen == max(i for i, v in enumerate(h["source_val_accuracy"]) if v == h["source_val_accuracy"].max())


def test_reverse_validation_selects_a_checkpoint():
    xs, ys, xt = small_problem()
    cfg = DannConfig(n_steps=60, eval_every=30, selection="reverse_validation", reverse_n_steps=30)
    model = DANN(cfg).fit(xs, ys, xt, seed=0)
    scores = model.history_["reverse_val_accuracy"]
    assert scores.shape == (2,) and ((0 <= scores) & (scores <= 1)).all()
    assert model.selected_step_ == model.history_["step"][np.flatnonzero(scores == scores.max())[-1]]


def test_bad_inputs_are_named():
    xs, ys, xt = small_problem()
    with pytest.raises(RuntimeError, match="not fitted"):
        DANN().predict(xt, "target")
    with pytest.raises(ValueError, match="source_y"):
        DANN().fit(xs, ys.astype(float), xt, seed=0)
    with pytest.raises(ValueError, match="target_x"):
        DANN().fit(xs, ys, xt[:, :, None], seed=0)
    with pytest.raises(ValueError, match="batch_size"):
        DannConfig(batch_size=5)
    with pytest.raises(ValueError, match="selection"):
        DannConfig(selection="oracle")
    model = DANN(DannConfig(n_steps=10, eval_every=10)).fit(xs, ys, xt, seed=0)
    with pytest.raises(ValueError, match="domain"):
        model.predict(xt, "test")


@pytest.mark.parametrize("key", ["mu_0", "lr_alpha", "weight_decay"])
def test_non_finite_numbers_are_refused(key):
    with pytest.raises(ValueError, match=f"{key} must be a finite number, got nan"):
        DannConfig(**{key: float("nan")})


def test_a_diverging_training_names_the_learning_rate():
    xs, ys, xt = small_problem()
    with pytest.raises(FloatingPointError, match=r"not finite at step \d+ of 20.*dann\.mu_0 \(now 1e\+30"):
        DANN(DannConfig(n_steps=20, eval_every=10, mu_0=1e30)).fit(xs, ys, xt, seed=0)
    with pytest.raises(ValueError, match="mu_0 must be > 0 and at most 3.403e\\+38"):
        DannConfig(mu_0=1e308)


def _source_side(model):
    """The parameters the source samples pass through: the (tied) adapter, the feature extractor
    and the skill predictor; and the domain classifier's, apart."""
    params = dict(model.network_.named_parameters())
    side = {k: v for k, v in params.items() if not k.startswith("domain_classifier")}
    return side, {k: v for k, v in params.items() if k.startswith("domain_classifier")}


def test_source_only_network_keeps_the_domain_loss_out_of_the_features():
    # dann.adversarial=false (the ablation) trains the same network with the reversal at
    # lambda = 0: the domain classifier still learns, but its loss reaches no layer below the
    # reversal. So the features and the skill predictor are the ones the source samples alone
    # make: another target set of the same size (the same batch draws) leaves them bit for bit
    # as they are, and only the domain classifier moves. With the reversal on, they move.
    xs, ys, xt = small_problem()
    other = clusters(len(xt), np.random.default_rng(99), 70.0)[0]  # another target set, as many samples
    cfg = DannConfig(n_steps=120, eval_every=40)
    for adversarial in (False, True):
        c = DannConfig(**{**cfg.__dict__, "adversarial": adversarial})
        a, b = DANN(c).fit(xs, ys, xt, seed=4), DANN(c).fit(xs, ys, other, seed=4)
        (side_a, dom_a), (side_b, dom_b) = _source_side(a), _source_side(b)
        assert a.network_.tied and side_a.keys() == side_b.keys() and len(dom_a) > 0
        assert not all(torch.equal(dom_a[k], dom_b[k]) for k in dom_a)  # the classifier saw the target
        same_side = all(torch.equal(side_a[k], side_b[k]) for k in side_a)
        same_embedding = np.array_equal(a.embed(xs, "source"), b.embed(xs, "source"))
        assert same_side == same_embedding == (not adversarial), adversarial
        if not adversarial:
            assert a.selected_step_ == b.selected_step_
            assert np.array_equal(a.predict(xs, "source"), b.predict(xs, "source"))
            assert (a.history_["lam"] == 0).all()
            assert np.array_equal(a.history_["label_loss"], b.history_["label_loss"])
        else:
            assert (a.history_["lam"] > 0).all()
