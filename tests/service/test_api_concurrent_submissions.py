"""100 submissions at once from concurrent clients: all accepted, all stored once, all run, and
never more than max_concurrent at a time."""
import threading
import time

import pytest

from fake_runs import TEST_RANKS, wait_for
from jobs.store import Store

pytestmark = pytest.mark.timeout(120)

CLIENTS, EACH, MAX_CONCURRENT = 10, 10, 3
QUICK = {"case": "poiseuille", "parameters": {"t_end": 0.02, "output_interval": 0.02},
         "ranks": TEST_RANKS}


def peak_overlap(intervals):
    events = sorted([(a, 1) for a, _ in intervals] + [(b, -1) for _, b in intervals])
    now = peak = 0
    for _, change in events:  # at a tie the end (-1) sorts first
        now += change
        peak = max(peak, now)
    return peak


def test_a_hundred_concurrent_submissions_are_all_kept_once_and_run_within_the_limit(start_server,
                                                                                    tmp_path):
    journal = tmp_path / "journal"
    server = start_server(WCSPH_MAX_CONCURRENT=MAX_CONCURRENT, FAKE_SOLVER_JOURNAL=journal)
    statuses, ids, lock = [], [], threading.Lock()
    go = threading.Barrier(CLIENTS)

    def client_thread():
        with server.client() as client:
            go.wait()
            for _ in range(EACH):
                response = client.post("/jobs", json=QUICK)
                with lock:
                    statuses.append(response.status_code)
                    ids.append(response.json().get("id"))

    threads = [threading.Thread(target=client_thread) for _ in range(CLIENTS)]
    [t.start() for t in threads]
    peak_seen = 0
    with server.client() as watcher:
        while any(t.is_alive() for t in threads) or len(ids) < CLIENTS * EACH:
            running = watcher.get("/jobs", params={"state": "running"}).json()["jobs"]
            peak_seen = max(peak_seen, len(running))
            time.sleep(0.02)
        [t.join() for t in threads]
        assert statuses == [202] * 100
        assert len(set(ids)) == 100

        def all_done():
            nonlocal peak_seen
            jobs = watcher.get("/jobs").json()["jobs"]
            peak_seen = max(peak_seen, sum(j["state"] == "running" for j in jobs))
            return all(j["state"] == "succeeded" for j in jobs) and jobs

        jobs = wait_for(all_done, timeout=90, interval=0.2)

    assert sorted(j["id"] for j in jobs) == sorted(ids)  # none lost, none duplicated
    assert [j["seq"] for j in jobs] == sorted(j["seq"] for j in jobs)
    assert peak_seen <= MAX_CONCURRENT
    store = Store(server.data_dir)
    stored = store.list()
    store.close()
    assert len(stored) == 100
    timestamps = [(j.started_at, j.finished_at) for j in stored]
    assert peak_overlap(timestamps) <= MAX_CONCURRENT
    starts, ends = {}, {}
    for line in journal.read_text().splitlines():  # the solver processes' own clocks
        event, pid, t = line.split()
        (starts if event == "start" else ends)[pid] = float(t)
    assert len(starts) == 100
    assert peak_overlap([(starts[p], ends[p]) for p in starts]) <= MAX_CONCURRENT
