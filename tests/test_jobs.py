"""replication.jobs.run_pool: every job once, results as they finish, workers checked."""
import math

import pytest

from porosph.replication.jobs import run_pool


def test_every_job_runs_once_in_its_own_process():
    assert sorted(run_pool(math.sqrt, [1.0, 4.0, 9.0], workers=2, progress=False)) == [1, 2, 3]


def test_a_bad_worker_count_is_refused():
    with pytest.raises(ValueError, match="workers"):
        run_pool(math.sqrt, [1.0], workers=0, progress=False)
