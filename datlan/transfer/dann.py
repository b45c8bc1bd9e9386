r"""Domain-adversarial neural network (DANN; Ganin et al. 2016), paper section 4.2.

A classifier of source samples that is trained so that its features cannot tell the source
domain from the target domain. The public API knows nothing about reinforcement learning: it
takes arrays of any widths and returns labels, embeddings and accuracies.

Architecture (paper Figure 2, docs/method.md, DATL_AN)::

    x_S (N_S, d_S) -> adapter_S --\                          /-> skill predictor   -> (N, L) logits
                                    > shared feature extractor
    x_T (N_T, d_T) -> adapter_T --/   (N, F) features       \-> GRL -> domain classifier -> (N,) logit

The adapters are linear maps to a common width ``C`` so that domains of different widths fit;
when both domains have the same width, ``tie_adapters`` (default) shares one adapter, because
then the input variables already correspond and an untied pair could align the domains with
an arbitrary linear twist. Training minimises ``L_y + L_d`` where the gradient of ``L_d``
reaches the feature extractor through the gradient reversal layer with coefficient
``lambda_p`` (so the features maximise it, paper eq. 6) and reaches the domain classifier
unscaled: this is Ganin et al.'s own implementation (their eq. 18 and the Caffe layer the
paper uses); the paper's eq. 8 writes a factor ``lambda`` on the classifier's step, which their
code does not apply.

Schedules are pure functions of progress ``p = step / n_steps``
(:mod:`datlan.transfer.schedules`). Each batch holds ``batch_size // 2`` source and as many
target samples. Inputs are standardised per domain (constant columns are centred only).
Model selection uses no target label: the checkpoint with the best source validation accuracy
(ties go to the later, more adapted checkpoint), or reverse validation (Ganin et al. 2016,
section 5.1.2), or the last checkpoint.

Determinism: parameters are initialised from a ``torch.Generator`` and batches are drawn from
a ``numpy.random.Generator``, both derived from the seed by :func:`datlan.rng.make_rng`; the
global torch seed is never touched. Every operation used (dense layers, ReLU, cross-entropy,
SGD) is deterministic on CPU, so the same seed gives bit-identical weights. Training and
inference run with ``config.n_threads`` torch threads (default 1), set for the duration of
each call and restored afterwards: the matrices here are tiny, so extra threads only add
synchronisation (on a loaded machine, spinning OpenMP threads made a 600-step fit 30x slower),
and a fixed count keeps results identical whatever the machine's core count. Torch's thread
count is process-wide, so do not call a DANN from several Python threads at once.

Shapes: ``N_S`` source samples, ``N_T`` target samples, ``d_S``/``d_T`` their widths, ``L``
skill labels, ``C`` common width, ``F`` feature width.

Example
-------
>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> source_x = rng.normal(size=(200, 2)); source_y = (source_x[:, 0] > 0).astype(int)
>>> target_x = rng.normal(size=(200, 3)) + 1.0
>>> dann = DANN(DannConfig(n_steps=200, eval_every=50)).fit(source_x, source_y, target_x, seed=0)
>>> dann.predict(target_x, "target").shape
(200,)
>>> dann.embed(source_x, "source").shape
(200, 32)
>>> 0.0 <= dann.domain_accuracy(source_x, target_x) <= 1.0
True
"""

from __future__ import annotations

import contextlib
import copy
import functools
from dataclasses import asdict

import numpy as np
import torch
from torch import nn

from datlan.rng import make_rng
from datlan.transfer.dann_config import DannConfig
from datlan.transfer.grl import gradient_reversal
from datlan.transfer.schedules import grl_coefficient, learning_rate

__all__ = [
    "DOMAINS",
    "DannConfig",
    "DomainAdversarialNetwork",
    "DANN",
    "reverse_validation_accuracy",
]

DOMAINS = ("source", "target")
_STATE_SCHEMA = "datlan.dann/1"


def _linear(n_in: int, n_out: int, generator: torch.Generator) -> nn.Linear:
    """A dense layer initialised as torch's default, but from ``generator``."""
    layer = nn.Linear(n_in, n_out)
    with torch.no_grad():
        nn.init.kaiming_uniform_(layer.weight, a=5**0.5, generator=generator)
        bound = 1.0 / n_in**0.5
        nn.init.uniform_(layer.bias, -bound, bound, generator=generator)
    return layer


class DomainAdversarialNetwork(nn.Module):
    """The network of paper Figure 2: adapters, feature extractor, skill predictor, domain classifier.

    Parameters
    ----------
    source_width, target_width : int
        Input widths ``d_S`` and ``d_T``.
    n_labels : int
        Number of skill labels ``L``.
    config : DannConfig
    generator : torch.Generator
        Draws the initial parameters.
    """

    def __init__(self, source_width: int, target_width: int, n_labels: int, config: DannConfig,
                 generator: torch.Generator) -> None:
        super().__init__()
        self.tied = config.tie_adapters and source_width == target_width
        adapter_s = _linear(source_width, config.common_width, generator)
        adapter_t = adapter_s if self.tied else _linear(target_width, config.common_width, generator)
        self.adapters = nn.ModuleList([adapter_s] if self.tied else [adapter_s, adapter_t])
        layers: list[nn.Module] = [nn.ReLU()]
        width = config.common_width
        for w in config.feature_widths:
            layers += [_linear(width, w, generator), nn.ReLU()]
            width = w
        self.feature_extractor = nn.Sequential(*layers)
        self.skill_predictor = nn.Sequential(
            _linear(width, config.predictor_width, generator), nn.ReLU(),
            _linear(config.predictor_width, n_labels, generator))
        self.domain_classifier = nn.Sequential(
            _linear(width, config.classifier_width, generator), nn.ReLU(),
            _linear(config.classifier_width, 1, generator))

    def features(self, x: torch.Tensor, domain: int) -> torch.Tensor:
        """Shared features ``(N, F)`` of inputs ``x (N, d_domain)``; ``domain`` 0 source, 1 target."""
        adapter = self.adapters[0 if self.tied else domain]
        return self.feature_extractor(adapter(x))

    def domain_logit(self, features: torch.Tensor, lam: float) -> torch.Tensor:
        """Domain classifier logit ``(N,)`` (positive: target) behind the reversal layer."""
        return self.domain_classifier(gradient_reversal(features, lam)).squeeze(1)


def _standardiser(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Column mean and scale of ``x (N, d)``; a constant column gets scale 1 (centred only)."""
    mean = x.mean(axis=0)
    scale = x.std(axis=0)
    scale[scale == 0.0] = 1.0
    return mean, scale


@contextlib.contextmanager
def _torch_threads(n: int):
    """Run the block with ``n`` torch threads, then restore the previous count."""
    previous = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(previous)


def _in_torch_threads(method):
    """Decorate a DANN method to run with ``self.config.n_threads`` torch threads."""
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        with _torch_threads(self.config.n_threads):
            return method(self, *args, **kwargs)
    return wrapper


def _as_inputs(x, name: str) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] == 0 or x.shape[1] == 0:
        raise ValueError(f"{name} must be a non-empty 2-D array (samples, width), got shape {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError(f"{name} holds NaN or infinite values; clean the samples first")
    return x


class DANN:
    """Unsupervised domain adaptation by a domain-adversarial network.

    Parameters
    ----------
    config : DannConfig

    Attributes
    ----------
    network_ : DomainAdversarialNetwork
        The selected network.
    classes_ : ndarray (L,)
        The distinct source labels; ``predict`` returns values from it.
    history_ : dict of ndarray (K,)
        One entry per checkpoint: ``step, progress, lam, lr, label_loss, domain_loss,
        source_val_accuracy, domain_accuracy`` (and ``reverse_val_accuracy`` with reverse
        validation). Losses are means over the steps since the previous checkpoint.
    selected_step_ : int
        Training step of the selected checkpoint.
    """

    def __init__(self, config: DannConfig = DannConfig()) -> None:
        self.config = config

    # ------------------------------------------------------------------ training
    @_in_torch_threads
    def fit(self, source_x, source_y, target_x, seed: int) -> "DANN":
        """Train on labelled source samples and unlabelled target samples.

        Parameters
        ----------
        source_x : array (N_S, d_S)
        source_y : int array (N_S,)
            Any integer labels (skill ids); they need not be contiguous.
        target_x : array (N_T, d_T)
        seed : int
            Root seed; the same seed gives the same weights.

        Returns
        -------
        self
        """
        cfg = self.config
        source_x = _as_inputs(source_x, "source_x")
        target_x = _as_inputs(target_x, "target_x")
        source_y = np.asarray(source_y)
        if source_y.shape != (source_x.shape[0],) or not np.issubdtype(source_y.dtype, np.integer):
            raise ValueError(f"source_y must be an integer array of shape ({source_x.shape[0]},), "
                             f"got {source_y.dtype} {source_y.shape}")
        self.classes_, labels = np.unique(source_y, return_inverse=True)
        self.source_mean_, self.source_scale_ = _standardiser(source_x)
        self.target_mean_, self.target_scale_ = _standardiser(target_x)

        order = make_rng(seed, "dann", "split").permutation(source_x.shape[0])
        n_val = int(round(cfg.validation_fraction * source_x.shape[0]))
        if cfg.selection != "last" and n_val == 0:
            raise ValueError(f"{source_x.shape[0]} source samples leave no validation sample at "
                             f"validation_fraction {cfg.validation_fraction}; give more samples or use selection 'last'")
        if n_val >= source_x.shape[0]:
            raise ValueError(f"validation_fraction {cfg.validation_fraction} leaves no source training sample")
        val_idx, train_idx = np.sort(order[:n_val]), np.sort(order[n_val:])

        xs = torch.from_numpy(self._standardise(source_x, 0)).float()  # (N_S, d_S)
        xt = torch.from_numpy(self._standardise(target_x, 1)).float()  # (N_T, d_T)
        ys = torch.from_numpy(labels.astype(np.int64))                 # (N_S,)
        xs_train, ys_train = xs[train_idx], ys[train_idx]
        xs_val, ys_val = xs[val_idx], ys[val_idx]

        init_seed = int(make_rng(seed, "dann", "init").integers(2**62))
        generator = torch.Generator().manual_seed(init_seed)
        net = DomainAdversarialNetwork(source_x.shape[1], target_x.shape[1], len(self.classes_), cfg, generator)
        optimiser = torch.optim.SGD(net.parameters(), lr=cfg.mu_0, momentum=cfg.momentum,
                                    weight_decay=cfg.weight_decay)
        half = cfg.batch_size // 2
        batch_rng = make_rng(seed, "dann", "batches")
        source_batches = batch_rng.integers(0, len(train_idx), size=(cfg.n_steps, half))  # (n_steps, B/2)
        target_batches = batch_rng.integers(0, xt.shape[0], size=(cfg.n_steps, half))     # (n_steps, B/2)
        domain_labels = torch.cat([torch.zeros(half), torch.ones(half)])                  # (B,)
        xs_all, xt_all = xs, xt

        history: dict[str, list] = {k: [] for k in ("step", "progress", "lam", "lr", "label_loss", "domain_loss",
                                                    "source_val_accuracy", "domain_accuracy")}
        if cfg.selection == "reverse_validation":
            history["reverse_val_accuracy"] = []
        best_score, best_state, best_step = -np.inf, None, 0
        label_losses, domain_losses = [], []
        for step in range(cfg.n_steps):
            p = step / cfg.n_steps
            lam = grl_coefficient(p, cfg.grl_gamma) if cfg.adversarial else 0.0
            lr = learning_rate(p, cfg.mu_0, cfg.lr_alpha, cfg.lr_beta)
            for group in optimiser.param_groups:
                group["lr"] = lr
            fs = net.features(xs_train[source_batches[step]], 0)
            ft = net.features(xt[target_batches[step]], 1)
            label_loss = nn.functional.cross_entropy(net.skill_predictor(fs), ys_train[source_batches[step]])
            domain_loss = nn.functional.binary_cross_entropy_with_logits(
                net.domain_logit(torch.cat([fs, ft]), lam), domain_labels)
            optimiser.zero_grad()
            (label_loss + domain_loss).backward()
            optimiser.step()
            label_losses.append(label_loss.item())
            domain_losses.append(domain_loss.item())
            if not np.isfinite(label_losses[-1] + domain_losses[-1]):
                raise FloatingPointError(
                    f"the DANN's loss is not finite at step {step + 1} of {cfg.n_steps} (label {label_losses[-1]}, "
                    f"domain {domain_losses[-1]}): training diverged; lower the initial learning rate "
                    f"dann.mu_0 (now {cfg.mu_0}, default {DannConfig.mu_0})")

            if (step + 1) % cfg.eval_every == 0 or step + 1 == cfg.n_steps:
                self.network_ = net
                history["step"].append(step + 1)
                history["progress"].append((step + 1) / cfg.n_steps)
                history["lam"].append(lam)
                history["lr"].append(lr)
                history["label_loss"].append(float(np.mean(label_losses)))
                history["domain_loss"].append(float(np.mean(domain_losses)))
                label_losses, domain_losses = [], []
                val_acc = self._accuracy(xs_val, ys_val) if n_val else np.nan
                history["source_val_accuracy"].append(val_acc)
                history["domain_accuracy"].append(self._domain_accuracy(xs_all, xt_all))
                if cfg.selection == "source_validation":
                    score = val_acc
                elif cfg.selection == "reverse_validation":
                    score = reverse_validation_accuracy(
                        self, source_x[train_idx], source_y[train_idx], source_x[val_idx], source_y[val_idx],
                        target_x, seed)
                    history["reverse_val_accuracy"].append(score)
                else:
                    score = step
                if score >= best_score:  # ties go to the later checkpoint
                    best_score, best_step = score, step + 1
                    best_state = copy.deepcopy(net.state_dict())
        net.load_state_dict(best_state)
        self.network_ = net.eval()
        self.selected_step_ = best_step
        self.history_ = {k: np.asarray(v, dtype=np.float64) for k, v in history.items()}
        self.history_["step"] = self.history_["step"].astype(np.int64)
        return self

    # ------------------------------------------------------------------ inference
    def _standardise(self, x: np.ndarray, domain: int) -> np.ndarray:
        mean, scale = ((self.source_mean_, self.source_scale_) if domain == 0
                       else (self.target_mean_, self.target_scale_))
        return (x - mean) / scale

    def _domain_index(self, domain: str) -> int:
        if domain not in DOMAINS:
            raise ValueError(f"domain must be one of {DOMAINS}, got {domain!r}")
        return DOMAINS.index(domain)

    def _check_fitted(self) -> None:
        if not hasattr(self, "network_"):
            raise RuntimeError("this DANN is not fitted; call fit(source_x, source_y, target_x, seed) first")

    def _tensor(self, x, domain: str) -> tuple[torch.Tensor, int]:
        self._check_fitted()
        d = self._domain_index(domain)
        x = _as_inputs(x, "x")
        width = (self.source_mean_ if d == 0 else self.target_mean_).shape[0]
        if x.shape[1] != width:
            raise ValueError(f"{domain} samples have width {width}, got x of width {x.shape[1]}")
        return torch.from_numpy(self._standardise(x, d)).float(), d

    @torch.no_grad()
    def _logits(self, x: torch.Tensor, d: int) -> torch.Tensor:
        return self.network_.skill_predictor(self.network_.features(x, d))

    @torch.no_grad()
    def _accuracy(self, x: torch.Tensor, y: torch.Tensor) -> float:
        return float((self._logits(x, 0).argmax(1) == y).double().mean())

    @torch.no_grad()
    def _domain_accuracy(self, xs: torch.Tensor, xt: torch.Tensor) -> float:
        net = self.network_
        hit_s = (net.domain_logit(net.features(xs, 0), 0.0) < 0).double().mean()
        hit_t = (net.domain_logit(net.features(xt, 1), 0.0) > 0).double().mean()
        return float((hit_s + hit_t) / 2)

    @_in_torch_threads
    def predict_proba(self, x, domain: str) -> np.ndarray:
        """Skill label probabilities ``(N, L)`` (columns follow ``classes_``) of samples of ``domain``."""
        xt, d = self._tensor(x, domain)
        return torch.softmax(self._logits(xt, d), dim=1).double().numpy()

    @_in_torch_threads
    def predict(self, x, domain: str) -> np.ndarray:
        """Predicted labels ``(N,)`` (values of ``classes_``) of samples ``x (N, d_domain)``."""
        xt, d = self._tensor(x, domain)
        return self.classes_[self._logits(xt, d).argmax(1).numpy()]

    @_in_torch_threads
    @torch.no_grad()
    def embed(self, x, domain: str) -> np.ndarray:
        """Shared features ``(N, F)`` of samples ``x (N, d_domain)`` of ``domain``."""
        xt, d = self._tensor(x, domain)
        return self.network_.features(xt, d).double().numpy()

    @_in_torch_threads
    def domain_accuracy(self, source_x, target_x) -> float:
        """Balanced accuracy of the domain classifier: the mean of its per-domain accuracies.

        0.5 is chance whatever the sizes of the two sets; adversarial training drives it there.
        """
        xs, _ = self._tensor(source_x, "source")
        xt, _ = self._tensor(target_x, "target")
        return self._domain_accuracy(xs, xt)

    # ------------------------------------------------------------------ persistence
    def state_dict(self) -> dict[str, torch.Tensor]:
        """Every learned tensor, for ``datlan.io`` to save (safetensors or torch weights_only)."""
        self._check_fitted()
        state = {f"network.{k}": v.detach().clone() for k, v in self.network_.state_dict().items()}
        for name in ("source_mean_", "source_scale_", "target_mean_", "target_scale_", "classes_"):
            state[name.rstrip("_")] = torch.from_numpy(np.ascontiguousarray(getattr(self, name)).copy())
        return state

    def config_dict(self) -> dict:
        """JSON-able description that, with :meth:`state_dict`, rebuilds the model."""
        self._check_fitted()
        cfg = asdict(self.config)
        cfg["feature_widths"] = list(cfg["feature_widths"])
        return {"schema": _STATE_SCHEMA, "config": cfg, "source_width": int(self.source_mean_.shape[0]),
                "target_width": int(self.target_mean_.shape[0]), "selected_step": int(self.selected_step_)}

    @classmethod
    def from_state(cls, state: dict[str, torch.Tensor], meta: dict) -> "DANN":
        """Rebuild a fitted model from :meth:`state_dict` and :meth:`config_dict` outputs."""
        if meta.get("schema") != _STATE_SCHEMA:
            raise ValueError(f"expected a DANN saved with schema {_STATE_SCHEMA!r}, got {meta.get('schema')!r}")
        model = cls(DannConfig(**meta["config"]))
        for name in ("source_mean", "source_scale", "target_mean", "target_scale", "classes"):
            setattr(model, name + "_", state[name].numpy().copy())
        net = DomainAdversarialNetwork(meta["source_width"], meta["target_width"], len(model.classes_),
                                       model.config, torch.Generator().manual_seed(0))
        net.load_state_dict({k[len("network."):]: v for k, v in state.items() if k.startswith("network.")})
        model.network_ = net.eval()
        model.selected_step_ = int(meta["selected_step"])
        return model


def reverse_validation_accuracy(model: DANN, source_x, source_y, source_val_x, source_val_y, target_x,
                                seed: int) -> float:
    """Reverse validation score of a fitted model (Ganin et al. 2016, section 5.1.2).

    The target samples, labelled by ``model``, become the source of a reverse DANN whose target
    is the source training set; the score is the reverse network's accuracy on the held-out
    source samples. No target label is used.

    Parameters
    ----------
    model : DANN
        Fitted (or being fitted) forward model.
    source_x (N, d_S), source_y (N,) : source training samples.
    source_val_x (V, d_S), source_val_y (V,) : held-out source samples.
    target_x (N_T, d_T) : target samples.
    seed : int

    Returns
    -------
    float
        Accuracy in [0, 1]; labels the reverse network never saw count as errors.
    """
    pseudo_y = model.predict(target_x, "target")
    cfg = model.config
    reverse_cfg = DannConfig(**{**asdict(cfg), "n_steps": cfg.reverse_n_steps, "selection": "last",
                                "eval_every": cfg.reverse_n_steps, "validation_fraction": 0.0})
    reverse = DANN(reverse_cfg).fit(target_x, pseudo_y, source_x, seed=seed)
    return float(np.mean(reverse.predict(source_val_x, "target") == np.asarray(source_val_y)))
