"""DELETE /jobs/{id} and the retention setting; disk usage in the job view; every error as
application/problem+json; an OpenAPI document that says what the service does."""
import pytest

from fake_runs import TEST_RANKS, processes_of, wait_for

pytestmark = pytest.mark.timeout(60)

QUICK = {"case": "poiseuille", "parameters": {"t_end": 0.1, "output_interval": 0.1}, "ranks": TEST_RANKS}
LONG = {"case": "poiseuille", "parameters": {"t_end": 60.0, "output_interval": 1.0}, "ranks": TEST_RANKS}
PROBLEM_KEYS = {"type", "title", "status", "detail"}


def finished(client, body=QUICK):
    job_id = client.post("/jobs", json=body).json()["id"]
    return wait_for(lambda: (j := client.get(f"/jobs/{job_id}").json())["state"] == "succeeded" and j)


def test_dismissing_a_finished_job_removes_it_and_its_files(server, client):
    job = finished(client)
    folder = server.data_dir / "jobs" / job["id"]
    assert job["disk_bytes"] > 0 and folder.exists()
    response = client.delete(f"/jobs/{job['id']}")
    assert response.status_code == 200 and response.json()["dismissed"]
    assert client.get(f"/jobs/{job['id']}").status_code == 404
    assert job["id"] not in [j["id"] for j in client.get("/jobs").json()["jobs"]]
    assert not folder.exists()
    assert client.delete(f"/jobs/{job['id']}").status_code == 404


def test_dismissing_a_running_job_cancels_it_and_then_removes_it(server, client):
    job_id = client.post("/jobs", json=LONG).json()["id"]
    wait_for(lambda: client.get(f"/jobs/{job_id}").json()["progress"])
    assert client.delete(f"/jobs/{job_id}").status_code == 200
    assert client.get(f"/jobs/{job_id}").status_code == 404  # gone from the API at once
    folder = server.data_dir / "jobs" / job_id
    wait_for(lambda: not folder.exists() and not processes_of(job_id), timeout=10)


def test_finished_jobs_are_deleted_after_the_retention_time(start_server):
    server = start_server(WCSPH_KEEP_SECONDS=1)
    with server.client() as client:
        job = finished(client)
        running = client.post("/jobs", json=LONG).json()["id"]
        wait_for(lambda: client.get(f"/jobs/{job['id']}").status_code == 404, timeout=15)
        assert not (server.data_dir / "jobs" / job["id"]).exists()
        assert client.get(f"/jobs/{running}").status_code == 200  # only finished ones go
        client.post(f"/jobs/{running}/cancel")


@pytest.mark.parametrize("method, path, body, status", [
    ("GET", "/nowhere", None, 404),
    ("GET", "/jobs/" + "0" * 32, None, 404),
    ("GET", "/jobs/not-an-id", None, 422),
    ("PUT", "/jobs", None, 405),
    ("GET", "/jobs?state=exploded", None, 422),
    ("POST", "/jobs", {"case": "poiseuille", "parameters": {"t_end": -1.0}}, 422),
    ("POST", "/jobs", {"case": None}, 422),
    ("POST", "/jobs", {"case": "poiseuille", "parameters": {f"k{i}": "x" * 100 for i in range(1000)}}, 413),
    ("GET", "/cases/sloshing", None, 404),
])
def test_every_error_is_a_problem_of_one_shape(client, method, path, body, status):
    response = client.request(method, path, json=body)
    assert response.status_code == status
    assert response.headers["content-type"] == "application/problem+json"
    problem = response.json()
    assert PROBLEM_KEYS <= set(problem) and problem["status"] == status
    assert isinstance(problem["detail"], str) and problem["type"].startswith("/problems/")


def test_a_refused_parameter_is_named_in_the_problem(client):
    problem = client.post("/jobs", json={**QUICK, "parameters": {"t_end": -1.0}}).json()
    assert problem["parameter"] == {"key": "t_end", "value": -1.0,
                                    "allowed": "float in (0, inf) or 'auto'", "problem": "out of range:"}


def test_the_openapi_document_describes_requests_errors_and_no_bearer_scheme_without_a_token(client):
    doc = client.get("/openapi.json").json()
    assert "securitySchemes" not in doc["components"]
    schemas = doc["components"]["schemas"]
    variants = schemas["JobRequest"]["oneOf"]
    assert len(variants) == len(client.get("/cases").json()["cases"])
    cavity = schemas["JobRequest_cavity"]
    assert cavity["properties"]["case"]["enum"] == ["cavity"] and cavity["additionalProperties"] is False
    resolution = cavity["properties"]["parameters"]["properties"]["resolution"]
    assert (resolution["type"], resolution["minimum"], resolution["maximum"]) == ("integer", 4, 2000)
    assert cavity["properties"]["ranks"]["type"] == "integer"
    submit = doc["paths"]["/jobs"]["post"]
    assert submit["requestBody"]["content"]["application/json"]["schema"] == {
        "$ref": "#/components/schemas/JobRequest"}
    assert {"202", "408", "413", "422", "507"} <= set(submit["responses"])
    for path, operations in doc["paths"].items():
        for operation in operations.values():
            for code, response in operation["responses"].items():
                if int(code) >= 400:
                    assert list(response["content"]) == ["application/problem+json"], (path, code)
    assert {"404", "429"} <= set(doc["paths"]["/jobs/{job_id}/events"]["get"]["responses"])
    assert "delete" in doc["paths"]["/jobs/{job_id}"]


def test_with_a_token_the_openapi_document_declares_the_bearer_scheme(start_server):
    server = start_server(WCSPH_API_TOKEN="t0ken")
    with server.client(headers={"Authorization": "Bearer t0ken"}) as client:
        doc = client.get("/openapi.json").json()
    assert doc["components"]["securitySchemes"]["bearer"]["scheme"] == "bearer"
    assert "security" not in doc["paths"]["/health"]["get"]
    assert doc["paths"]["/jobs"]["get"]["security"] == [{"bearer": []}]
    assert "401" in doc["paths"]["/jobs"]["get"]["responses"]
