"""With WCSPH_API_TOKEN set every endpoint but /health needs it as a bearer token."""
import pytest

from live_server import LiveServer, kill_job_processes

pytestmark = pytest.mark.timeout(60)

TOKEN = "s3cret-token"
JOB = "0" * 32


@pytest.fixture(scope="module")
def guarded(tmp_path_factory):
    server = LiveServer(tmp_path_factory.mktemp("auth") / "data", WCSPH_API_TOKEN=TOKEN).start()
    yield server
    server.stop()
    kill_job_processes(server.data_dir)


ENDPOINTS = [("GET", "/cases"), ("GET", "/jobs"), ("POST", "/jobs"), ("GET", f"/jobs/{JOB}"),
             ("POST", f"/jobs/{JOB}/cancel"), ("GET", f"/jobs/{JOB}/log"),
             ("GET", f"/jobs/{JOB}/events"), ("GET", f"/jobs/{JOB}/results"),
             ("GET", f"/jobs/{JOB}/results/fields.nc")]


@pytest.mark.parametrize("headers", [{}, {"Authorization": "Bearer wrong"},
                                     {"Authorization": f"Basic {TOKEN}"},
                                     {"Authorization": f"Bearer {TOKEN}x"}],
                         ids=["none", "wrong", "not-bearer", "longer"])
@pytest.mark.parametrize("method, path", ENDPOINTS)
def test_without_the_right_token_every_endpoint_is_a_401(guarded, method, path, headers):
    with guarded.client() as client:
        response = client.request(method, path, headers=headers,
                                  json={"case": "cavity"} if method == "POST" else None)
    assert response.status_code == 401
    assert response.headers["www-authenticate"] == "Bearer"


def test_with_the_right_token_the_api_answers(guarded):
    with guarded.client(headers={"Authorization": f"Bearer {TOKEN}"}) as client:
        assert client.get("/cases").status_code == 200
        assert client.get(f"/jobs/{JOB}").status_code == 404  # past the check, an unknown job


def test_health_stays_open(guarded):
    with guarded.client() as client:
        assert client.get("/health").status_code == 200
