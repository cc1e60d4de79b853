"""The client side of a Dask batch before anything is sent (nhplan.batch.cluster._prepare): a robot
whose meshes do not resolve at the client is warned about there, once, as a local run warns;
no scheduler is needed for this."""

from __future__ import annotations

import warnings

from conftest import CONFIGS, absolute_run

from nhplan.batch import Job, cluster
from nhplan.exceptions import MeshWarning


def _job(i, data, tmp_path):
    return Job(i, f"{i:04d}_case", overrides={}, data=data, source="batch.yaml", base_dir=tmp_path)


def test_missing_meshes_warned_once_per_robot_at_the_client(tmp_path):
    data = absolute_run(CONFIGS / "turtlebot3_plan.yaml")  # its meshes are not in the corpus
    jobs = [_job(i, data, tmp_path) for i in range(3)]
    rows = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ready, bundles = cluster._prepare(jobs, tmp_path / "out", lambda job, r: rows.append(r))
    mesh = [w for w in caught if issubclass(w.category, MeshWarning)]
    assert len(ready) == 3 and len(bundles) == 1 and not rows
    assert len(mesh) == 1, [str(w.message) for w in mesh]
    text = str(mesh[0].message)
    assert "turtlebot3_burger.urdf" in text and "do not resolve" in text
    (bundle,) = bundles.values()
    assert bundle.missing  # and they were not sent


def test_a_robot_whose_files_all_resolve_gives_no_warning(tmp_path):
    data = absolute_run(CONFIGS / "pioneer_plan.yaml")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cluster._prepare([_job(0, data, tmp_path)], tmp_path / "out", lambda job, r: None)
    assert not [w for w in caught if issubclass(w.category, MeshWarning)]


def test_a_case_with_a_map_is_refused_before_it_is_sent(tmp_path):
    data = absolute_run(CONFIGS / "pioneer_map_doorway.yaml")
    data["world"]["map"] = str(CONFIGS / "maps" / "corridor.yaml")
    rows = []
    ready, _ = cluster._prepare([_job(0, data, tmp_path)], tmp_path / "out",
                                lambda job, r: rows.append(r))  # fmt: skip
    assert not ready
    ((row,),) = rows
    assert row.status == "invalid"
    assert "world.map" in row.message and "without --scheduler" in row.message
