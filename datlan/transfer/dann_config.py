"""The DANN's numbers (:class:`DannConfig`), apart from :mod:`datlan.transfer.dann`.

The network needs torch; its configuration does not, so that the config validation and the
agents that only read a DANN's results (:mod:`datlan.agents.datlan` in the pipeline) start
without importing torch. :mod:`datlan.transfer.dann` re-exports :class:`DannConfig`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

__all__ = ["DannConfig"]

_SELECTIONS = ("source_validation", "reverse_validation", "last")
#: The largest learning rate torch can apply to the float32 weights.
_FLOAT32_MAX = float(np.finfo(np.float32).max)


@dataclass(frozen=True)
class DannConfig:
    """Numbers of the DANN; defaults equal ``conf/dann/default.yaml``.

    Attributes
    ----------
    common_width : int
        Output width ``C`` of the domain adapters.
    feature_widths : tuple of int
        Widths of the shared feature extractor's layers; the last one is ``F``.
    predictor_width, classifier_width : int
        Hidden width of the skill predictor and of the domain classifier.
    n_steps : int
        SGD steps; progress is ``p = step / n_steps``.
    batch_size : int
        Samples per step, half source and half target (must be even).
    mu_0 : float
        Initial learning rate of ``mu_p = mu_0 / (1 + lr_alpha p) ** lr_beta``.
    momentum, weight_decay : float
        SGD parameters.
    grl_gamma, lr_alpha, lr_beta : float
        Schedule constants (Ganin et al. 2016: 10, 10, 0.75).
    adversarial : bool
        False trains the same network with ``lambda = 0`` (the domain classifier still learns,
        on features it cannot shape): the source-only baseline.
    tie_adapters : bool
        Share one adapter when both domains have the same width.
    validation_fraction : float
        Share of source samples held out for model selection.
    eval_every : int
        Steps between checkpoints (training curve and model selection).
    selection : str
        ``source_validation``, ``reverse_validation`` or ``last``.
    reverse_n_steps : int
        Steps of each reverse network in reverse validation.
    n_threads : int
        Torch threads while fitting and predicting (see the module docstring).
    """

    common_width: int = 32
    feature_widths: tuple[int, ...] = field(default=(64, 32))
    predictor_width: int = 32
    classifier_width: int = 32
    n_steps: int = 2000
    batch_size: int = 64
    mu_0: float = 0.05
    momentum: float = 0.9
    weight_decay: float = 0.0
    grl_gamma: float = 10.0
    lr_alpha: float = 10.0
    lr_beta: float = 0.75
    adversarial: bool = True
    tie_adapters: bool = True
    validation_fraction: float = 0.2
    eval_every: int = 100
    selection: str = "source_validation"
    reverse_n_steps: int = 500
    n_threads: int = 1

    def __post_init__(self) -> None:
        object.__setattr__(self, "feature_widths", tuple(int(w) for w in self.feature_widths))
        for name in ("common_width", "predictor_width", "classifier_width", "n_steps", "eval_every",
                     "reverse_n_steps", "n_threads"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if not self.feature_widths or min(self.feature_widths) < 1:
            raise ValueError(f"feature_widths must be a non-empty list of widths >= 1, got {self.feature_widths}")
        if self.batch_size < 2 or self.batch_size % 2:
            raise ValueError(f"batch_size must be even and >= 2 (half source, half target), got {self.batch_size}")
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"{f.name} must be a finite number, got {value}")
        if not 0 < self.mu_0 <= _FLOAT32_MAX:
            raise ValueError(f"mu_0 must be > 0 and at most {_FLOAT32_MAX:.4g} (the network trains in float32), "
                             f"got {self.mu_0}")
        if not 0.0 <= self.momentum < 1.0:
            raise ValueError(f"momentum must lie in [0, 1), got {self.momentum}")
        if not 0.0 <= self.validation_fraction < 1.0:
            raise ValueError(f"validation_fraction must lie in [0, 1), got {self.validation_fraction}")
        if self.selection not in _SELECTIONS:
            raise ValueError(f"selection must be one of {_SELECTIONS}, got {self.selection!r}")
        if self.selection != "last" and self.validation_fraction == 0.0:
            raise ValueError(f"selection {self.selection!r} needs validation_fraction > 0; use selection 'last'")
