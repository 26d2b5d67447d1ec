"""dps.ray: sweeps and evaluations as Ray tasks on a local cluster give the local records."""

import pytest

ray = pytest.importorskip("ray")

import dps  # noqa: E402
import dps.ray  # noqa: E402
from conftest import without_seconds  # noqa: E402


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_a_sweep_on_ray_is_the_local_sweep(cluster):
    vary = ["similarity=0.5:0.9:0.1"]
    path = "scenarios/experiment-1a-blue-ball.dps"
    assert dps.ray.sweep(path, vary, shards=3) == dps.sweep(path, vary)


def test_an_evaluation_on_ray_is_the_local_evaluation(cluster):
    suite = ["scenarios/suite/exp2-one-toy.dps", "scenarios/suite/lid-box.dps"]
    remote = dps.ray.eval(suite, seeds="1..4")
    assert without_seconds(remote) == without_seconds(dps.eval(suite, seeds="1..4"))
    assert remote[-1]["runs"] == 8
