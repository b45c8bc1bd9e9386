"""conf/dann/default.yaml and conf/knn/default.yaml against the library's defaults.

Every value is written twice, in conf/ (with its source) and as the frozen dataclass's default
for callers of the library (docs/developing.md, "Config"); one test per pair keeps them equal.
"""

from datlan.transfer.dann_config import DannConfig
from datlan.transfer.knn import KnnConfig
from stages._common import compose


def test_conf_dann_is_the_default_dann_config():
    assert compose(reads=("dann",)).dann == DannConfig()


def test_conf_knn_is_the_default_knn_config():
    assert compose(reads=("knn",)).knn == KnnConfig()


def test_the_pair_check_sees_a_changed_value():
    # the comparison is field by field: one value changed on the command line breaks equality
    assert compose(["knn.k=7"], reads=("knn",)).knn != KnnConfig()
    assert compose(["dann.mu_0=0.01"], reads=("dann",)).dann != DannConfig()
