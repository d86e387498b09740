"""The middlewares: the body limit, the Server-Timing header, the response cache."""

from resetlab.api import deps
from resetlab.api.compute import Computations


def test_body_limit_is_413(client):
    r = client.post(
        "/api/analyze",
        content=b'{"controllers": [' + b" " * (2 * 1024 * 1024) + b"]}",
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 413 and "2 MB" in r.json()["detail"][0]["msg"]


def test_server_timing_header(client):
    r = client.post("/api/analyze", json={"controllers": [{"preset": "pid"}], "freq_hz": [10.0], "margins": False})
    name, dur = r.headers["server-timing"].split(";dur=")
    assert name == "app" and 0 < float(dur) < 10_000
    assert client.get("/api/health").headers["server-timing"].startswith("app;dur=")


class CountedAnalyses(Computations):
    def __init__(self):
        super().__init__()
        self.calls = 0

    def analyze(self, req):
        self.calls += 1
        return super().analyze(req)


def test_identical_analyses_are_answered_from_memory(new_client):
    client, counted = new_client(static_dir=None), CountedAnalyses()
    client.app.dependency_overrides[deps.computations] = lambda: counted
    body = {"controllers": [{"preset": "pid"}], "freq_hz": [10.0, 20.0], "margins": False}
    first, second = (client.post("/api/analyze", json=body) for _ in range(2))
    assert counted.calls == 1 and first.content == second.content
    assert second.headers["content-type"] == "application/json"
    client.post("/api/analyze", json=body | {"freq_hz": [10.0]})
    assert counted.calls == 2
    for _ in range(2):  # refusals are not kept
        assert (
            client.post(
                "/api/analyze", json=body | {"controllers": [{"preset": "pid", "params": {"k_p": -1}}]}
            ).status_code
            == 422
        )
    assert counted.calls == 2 + 2


def test_an_analysis_is_sent_as_its_parts_which_make_one_document(new_client):
    import orjson

    from resetlab.api.serialize import Joined, PartsResponse, dumps

    big = b"1" * PartsResponse.JOIN_BYTES
    assert PartsResponse([big, b",", b"2"]).parts == [big, b",", b"2"]  # a large answer: its parts, not copied
    assert PartsResponse([b"[1", b",", b"2]"]).parts == [b"[1,2]"]  # a small one: one message

    joined = Joined({"freq_hz": [1.0, 2.5]}, "results", [b'{"id":"a"}', b'{"id":"b","x":[1,null]}'])
    assert b"".join(joined.parts()) == dumps(joined.content())
    assert orjson.loads(b"".join(Joined({"n": 1}, "results", []).parts())) == {"n": 1, "results": []}
    client = new_client(static_dir=None)
    body = {"controllers": [{"preset": "pid"}, {"preset": "picid"}], "freq_hz": [10.0, 20.0], "margins": False}
    first, second = (client.post("/api/analyze", json=body) for _ in range(2))  # computed, then from the cache
    for r in (first, second):
        assert int(r.headers["content-length"]) == len(r.content) and r.content == first.content
    assert [res["id"] for res in orjson.loads(first.content)["results"]] == ["pid", "picid"]


def test_the_caches_share_one_byte_budget():
    from resetlab.api import compute
    from resetlab.api.middleware import ResponseCache
    from resetlab.core import describing, hidden
    from resetlab.core.cache import CACHE_BYTES

    caches = [
        ResponseCache(None).cache,  # type: ignore[arg-type]
        compute._ANALYSES,
        compute._CONTROLLERS,
        describing._DECOMPOSITIONS_BY_CONTENT,
        describing._RESPONSES_BY_CONTENT,
        hidden._HIDDEN_BASES,
    ]
    assert sum(c.max_bytes for c in caches) == CACHE_BYTES
