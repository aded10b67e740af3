"""juggler.sweep on dask.distributed: the table of a 20-sample sweep on a local cluster of
2 process workers equals the serial one and the C++ run_sweep's (every column but wall_s,
the run's own wall time), whatever the batching; the columns are the C++ sweep_columns;
bad specs raise the C++ messages."""
import numpy as np
import pytest

import juggler as j

pytestmark = pytest.mark.filterwarnings("ignore:make_current is deprecated:DeprecationWarning")

VARY = ["world.rebound.restitution=scale:0.98:1.02", "planner.ball.drag_coefficient=uniform:0.4:0.5"]


@pytest.fixture(scope="module")
def case1_noise():
    from conftest import SOURCE_DIR
    return str(SOURCE_DIR / "examples" / "scenarios" / "case1_noise.yaml")


@pytest.fixture(scope="module")
def serial(case1_noise):
    return j.sweep_serial(case1_noise, VARY, samples=20, seed=7, kinematic=True)


def assert_same_table(a, b):
    assert a.dtype == b.dtype and a.shape == b.shape
    for name in a.dtype.names:
        if name != "wall_s":
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_serial_table_is_the_cpp_sweep(case1_noise, serial):
    from juggler.sweep import make_spec, table
    _, spec = make_spec(case1_noise, VARY, samples=20, seed=7, kinematic=True)
    assert list(serial.dtype.names) == spec.columns()
    assert serial.dtype.names[:4] == ("sample", "sensor_seed", "world.rebound.restitution",
                                      "world.rebound.restitution_draw")
    np.testing.assert_array_equal(serial["sample"], np.arange(20))
    cpp = table(spec.columns(), [r.fields() for r in j.run_sweep(spec, threads=2)])
    assert_same_table(serial, cpp)
    # the draws: factors in [0.98, 1.02), values in [0.4, 0.5), each sample a new draw
    f = serial["world.rebound.restitution_draw"]
    assert np.all((f >= 0.98) & (f < 1.02)) and len(set(f)) == 20
    np.testing.assert_allclose(serial["world.rebound.restitution"], 0.8 * f, rtol=1e-15)
    assert np.all(serial["impacts"] == 10) and np.all(np.isfinite(serial["p95_error_mm"]))


def test_dask_local_cluster_of_two_workers_equals_serial(case1_noise, serial):
    from dask.distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        assert len(client.nthreads()) == 2
        d = j.dask_sweep(case1_noise, VARY, samples=20, seed=7, kinematic=True, client=client)
        assert_same_table(d, serial)
        # a scheduler address, and batches of 3 (tasks finishing in any order)
        d3 = j.dask_sweep(case1_noise, VARY, samples=20, seed=7, kinematic=True, client=cluster.scheduler_address,
                     batch_size=3)
        assert_same_table(d3, serial)
        # another seed, another table
        other = j.dask_sweep(case1_noise, VARY, samples=20, seed=8, kinematic=True, client=client)
        assert not np.array_equal(other["world.rebound.restitution_draw"], serial["world.rebound.restitution_draw"])


def test_default_starts_its_own_local_cluster(case1_noise, serial):
    d = j.dask_sweep(case1_noise, VARY, samples=3, seed=7, kinematic=True, workers=1)
    assert_same_table(d, serial[:3])


def test_bad_specs_raise_the_cpp_messages(case1_noise):
    with pytest.raises(ValueError, match="world.rebound.restitution"):
        j.sweep_serial(case1_noise, ["world.rebound.restitution=uniform:2:1"], samples=2)
    with pytest.raises(ValueError, match="SweepSpec.samples = 0"):
        j.sweep_serial(case1_noise, VARY, samples=0)
    with pytest.raises(RuntimeError, match="no_such.yaml"):
        j.sweep_serial("no_such.yaml", VARY, samples=2)
    with pytest.raises(TypeError, match="expected a YAML file path or a scenario dict"):
        j.dask_sweep(42)


def test_sweep_is_the_module_and_calling_it_is_deprecated(case1_noise, serial, tmp_path):
    """juggler.sweep is the submodule (its write_csv is reachable as documented); calling
    it still runs dask_sweep for one release, with a DeprecationWarning."""
    import types
    assert isinstance(j.sweep, types.ModuleType) and j.sweep.write_csv is not None
    assert j.sweep.dask_sweep is j.dask_sweep
    path = tmp_path / "t.csv"
    j.sweep.write_csv(serial[:2], str(path))
    assert path.read_text().count("\n") == 3  # header + 2 rows
    with pytest.warns(DeprecationWarning, match="juggler.dask_sweep"):
        d = j.sweep(case1_noise, VARY, samples=2, seed=7, kinematic=True, workers=1)
    assert_same_table(d, serial[:2])
