"""MetricsConfig: defaults equal conf/metrics/default.yaml; bad values are named.

Unknown keys and wrong types in conf/metrics are the config's to refuse (tests/test_config.py,
``test_metrics_are_checked_field_by_field_naming_the_key``).
"""

import pytest

from datlan.metrics import MetricsConfig


def test_defaults_equal_conf():
    from stages._common import compose  # conf/metrics/default.yaml as a stage composes it

    assert compose(reads=("metrics",)).metrics == MetricsConfig()


def test_bad_values_are_named():
    with pytest.raises(ValueError, match="jumpstart_first"):
        MetricsConfig(jumpstart_first=21, jumpstart_last=20)
    with pytest.raises(ValueError, match="interval"):
        MetricsConfig(interval="normal")
    with pytest.raises(ValueError, match="convergence_window"):
        MetricsConfig(convergence_window=0)
