"""heliodon.farm over a Dask LocalCluster bound to 127.0.0.1: the same frames as one process."""

import numpy as np
import pytest

import heliodon
from test_render import DAY

distributed = pytest.importorskip("distributed")


def test_farm_equals_a_single_process_run(tmp_path):
    scene = heliodon.Scene(DAY, base=str(tmp_path))
    local = scene.render_sequence(spp=2, seed=9, progress=None)
    # processes=False: the workers are threads of this process, talking TCP on 127.0.0.1
    # (heliodon releases the GIL, so they render in parallel); a cluster of processes
    # would take seconds to start on CI.
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1",
        dashboard_address=None,
    ) as cluster, distributed.Client(cluster) as client:
        farmed = heliodon.farm.render(scene, None, client, spp=2, seed=9, threads=1)
        assert len(farmed) == 3
        for a, b in zip(local, farmed):
            assert np.array_equal(a.radiance, b.radiance) and np.array_equal(a.alpha, b.alpha)
            assert a.metadata == b.metadata
        one = heliodon.farm.render(scene, [2], client, spp=2, seed=9)
        assert np.array_equal(one[0].radiance, local[2].radiance)
        with pytest.raises(ValueError, match="frame 7 is outside"):
            heliodon.farm.render(scene, [7], client)
