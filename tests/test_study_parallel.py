"""The process pool and a Dask cluster (LocalCluster) give archives identical to serial."""
import pytest

from solvers.optimize import Study, parse_study, read_archive
from tests._study_util import strip_times, zdt1_doc


def _records(tmp_path, name, **kw):
    doc = zdt1_doc(pop=10, gens=3, seed=21, family_params={"fail_x1_between": [0.6, 0.62]},
                   duplicate_tolerance=0.02)
    res = Study(parse_study(doc), tmp_path / f"{name}.jsonl", **kw).run()
    return res, strip_times(read_archive(tmp_path / f"{name}.jsonl").records)


def test_pool_and_dask_archives_identical_to_serial(tmp_path):
    distributed = pytest.importorskip("distributed")
    r_serial, serial = _records(tmp_path, "serial", workers=1)
    r_pool, pool = _records(tmp_path, "pool", workers=2)
    assert r_pool.evaluations == r_serial.evaluations
    assert pool == serial
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        r_dask, dask = _records(tmp_path, "dask", dask=cluster.scheduler_address)
    assert dask == serial
    assert r_dask.apof_size == r_serial.apof_size
    assert {r["status"] for r in serial} >= {"ok"}
