"""Feature constructions for linear function approximation: the Fourier basis (docs/method.md, Learners)."""

from datlan.features.fourier import (
    FourierBasis,
    FourierConfig,
    fourier_coefficients,
    fourier_features,
    fourier_features_sparse,
    sparse_coefficients,
)

__all__ = [
    "FourierBasis",
    "FourierConfig",
    "fourier_coefficients",
    "fourier_features",
    "fourier_features_sparse",
    "sparse_coefficients",
]
