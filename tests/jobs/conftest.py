"""Fixtures for the jobs tests: a store in a temporary folder, and queues cleaned up after use."""
import pytest

from fake_runs import fake_launcher, kill_leftovers
from jobs.queue import JobQueue
from jobs.store import Store


@pytest.fixture
def store(tmp_path):
    store = Store(tmp_path / "data")
    yield store
    kill_leftovers(store)
    store.close()


@pytest.fixture
def make_queue(store):
    """Build queues on the test's store; afterwards stop them and kill whatever their jobs left."""
    queues = []

    def make(max_concurrent=2, grace=2.0, launcher=None, data_store=None):
        queue = JobQueue(data_store or store, launcher or fake_launcher(grace), max_concurrent,
                         poll_interval=0.05)
        queues.append(queue)
        return queue

    yield make
    for queue in queues:
        queue.stop()

