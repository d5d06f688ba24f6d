"""The JSON API of ``demdt serve`` against the CLI it fronts: ``{}`` is ``demdt recommend``, every
answer has the ``--json`` keys and values of the same command line, bad input is a 400 naming the
field (never a 500 or a traceback), an upload is read in a temp dir only and is limited in size."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from demdt.model.config import loads_setup
from demdt.advisor import recommend

CASES = Path(__file__).resolve().parents[1] / "liggghts" / "scripts" / "cases"

BASE = (CASES / "base.in").read_text()


def test_empty_request_is_the_cli_without_flags(server, cli_json):
    status, headers, body, _ = server.post("/api/recommend", {})
    code, cli, _ = cli_json("recommend")
    assert status == 200
    assert body == cli
    assert headers["X-Demdt-Exit-Code"] == str(code) == str(body["exit_code"])
    assert json.loads(headers["X-Demdt-Warnings"])  # the base case's 1 % overlap warning, as on stderr


def test_recommend_with_flags_equals_the_cli(server, cli_json):
    req = {"radius": ["1cm", "2cm"], "wall": True, "law": "linear", "target_error": 0.02, "speeds": 3,
           "velocity": "1..5 m/s", "wall_material": "rubber"}
    status, _, body, _ = server.post("/api/recommend", req)
    _, cli, _ = cli_json("recommend", "--radius", "1cm", "--radius", "2cm", "--wall", "--law", "linear",
                         "--target-error", "0.02", "--speeds", "3", "--velocity", "1..5 m/s", "--wall-material", "rubber")
    assert status == 200 and body == cli and len(body["pairs"]) == 5


def test_collide_equals_the_cli(server, cli_json):
    status, headers, body, _ = server.post("/api/collide", {"dt_fraction": "0.01", "velocity": "1,2"})
    code, cli, _ = cli_json("collide", "--dt-fraction", "0.01", "--velocity", "1,2")
    assert status == 200 and body == cli and isinstance(body, list) and len(body) == 2
    assert headers["X-Demdt-Exit-Code"] == str(code)


def _normalised(obj, folder: str):
    return json.loads(json.dumps(obj).replace(folder.rstrip("/") + "/", ""))


def test_check_equals_the_cli(server, cli_json, tmp_path):
    shutil.copy(CASES / "base.in", tmp_path / "base.in")
    req = {"script": BASE, "script_name": "base.in", "velocity": "0.5..3"}
    status, headers, body, _ = server.post("/api/check", req)
    code, cli, _ = cli_json("check", str(tmp_path / "base.in"), "--velocity", "0.5..3")
    assert status == 200
    assert body == _normalised(cli, str(tmp_path))
    assert body["script"] == "base.in" and headers["X-Demdt-Exit-Code"] == str(code)


def test_check_multipart_upload_and_report(server):
    boundary = "demdtboundary"
    parts = [f'--{boundary}\r\nContent-Disposition: form-data; name="script"; filename="../../in.base"\r\n'
             f"Content-Type: text/plain\r\n\r\n{BASE}\r\n",
             f'--{boundary}\r\nContent-Disposition: form-data; name="velocity"\r\n\r\n0.5..3\r\n', f"--{boundary}--\r\n"]
    status, _, body, _ = server.post("/api/report/check", raw="".join(parts).encode(),
                                     content_type=f"multipart/form-data; boundary={boundary}")
    assert status == 200, body
    assert body["result"]["script"] == "in.base"           # the name without its folders
    assert "in.base" in body["report"] and "/tmp" not in body["report"]
    assert body["command_line"] == "demdt check --velocity 0.5..3 SCRIPT"


@pytest.mark.parametrize("script", ["include /etc/passwd\n", "include ../../../../../../etc/passwd\n",
                                    "include /dev/zero\n", "variable f string /etc/hostname\ninclude ${f}\n"])
def test_check_reads_nothing_outside_its_temp_dir(server, script):
    status, _, body, text = server.post("/api/check", {"script": script})
    assert status == 400 and body["field"] == "script"
    assert "reads only the uploaded files" in body["error"] and "root:" not in text


def test_upload_limit(server):
    big = "# " + "x" * (2 * 1024 * 1024) + "\n"
    status, _, body, _ = server.post("/api/check", {"script": big})
    assert status == 413 and body["field"] == "script" and "2 MB" in body["error"]
    status, _, body, _ = server.post("/api/recommend", raw=b"{" + b" " * (3 * 1024 * 1024) + b"}")
    assert status == 413


def test_report_has_curve_command_line_and_a_toml_that_gives_the_same_step(server):
    req = {"radius": ["2cm..4cm"], "bins": "2", "wall": True, "target_error": "3%", "phase": "worst",
           "material": "glass", "youngs_modulus": "60 GPa"}
    status, _, rep, _ = server.post("/api/report/recommend", req)
    assert status == 200
    r = rep["result"]
    assert rep["command_line"] == ("demdt recommend --material glass --youngs-modulus '60 GPa' --wall "
                                   "--radius 2cm..4cm --bins 2 --target-error 3% --phase worst")
    c = rep["curve"]
    assert len(c["dt_s"]) == len(c["worst_percent"]) == len(c["phase0_percent"]) > 50
    assert c["pair"] == r["binding"]["pair"] and c["target_percent"] == 3.0
    # the worst-phase curve crosses the target next to the recommended step (its own speed, the search's phases)
    below = [e for dt, e in zip(c["dt_s"], c["worst_percent"]) if dt < 0.98 * r["dt_s"]]
    assert below and max(below) < 3.0
    assert all(p is None or w is None or p <= w + 1e-12 for p, w in zip(c["phase0_percent"], c["worst_percent"]))
    setup = loads_setup(rep["toml"])
    again = recommend(setup.contact_set(), **setup.run.recommend_kwargs())
    assert again.dt_s == r["dt_s"]
    assert rep["csv"].splitlines()[0].startswith("pair,dt_s,") and len(rep["csv"].splitlines()) == 1 + len(r["pairs"])


def test_schema_comes_from_the_cli_parser(server):
    status, _, body, _ = server.get("/api/schema")
    assert status == 200
    keys = {f["key"] for f in body["commands"]["recommend"]}
    assert {"radius", "material", "wall", "target_error", "velocity", "model", "metric", "phase"} <= keys
    assert not keys & {"config", "json", "help"}
    model = next(f for f in body["commands"]["recommend"] if f["key"] == "model")
    assert model["keys"] == ["model", "law"] and "hertz-mindlin" in model["choices"]


def test_validate(server, cli_error):
    assert server.post("/api/validate/recommend", {"radius": "2cm"})[0] == 200
    status, _, body, _ = server.post("/api/validate/recommend", {"target_error": "5"})
    assert status == 400 and body["field"] == "target_error"
    assert body["cli_message"] == cli_error("recommend", "--target-error", "5")


def test_static_files_are_all_served_by_demdt(server):
    status, _, _, page = server.get("/")
    assert status == 200 and "/static/app.js" in page
    static = Path(__file__).resolve().parents[2] / "src" / "demdt" / "web" / "static"
    for f in static.iterdir():
        text = f.read_text()
        for scheme in ("http://", "https://"):
            # the one URL is the SVG namespace name, an identifier that is never fetched
            assert text.replace("http://www.w3.org/2000/svg", "").count(scheme) == 0, f.name
        assert server.get("/static/" + f.name)[0] == 200
    assert server.get("/static/../app.py")[0] == 404
    assert server.get("/api/nothing")[0] == 404
    assert server.get("/api/recommend")[0] == 405


BAD = [
    # recommend: values (checked by the CLI's own parsers)
    ("recommend", {"target_error": "5"}, "target_error"),
    ("recommend", {"target_error": "150%"}, "target_error"),
    ("recommend", {"target_error": "abc"}, "target_error"),
    ("recommend", {"velocity": "-1..2"}, "velocity"),
    ("recommend", {"velocity": "3 kg"}, "velocity"),
    ("recommend", {"velocity": "nan"}, "velocity"),
    ("recommend", {"radius": "0"}, "radius"),
    ("recommend", {"radius": "-1cm"}, "radius"),
    ("recommend", {"radius": ["1cm", "abc"]}, "radius"),
    ("recommend", {"radius": "3 kg"}, "radius"),
    ("recommend", {"diameter": "x"}, "diameter"),
    ("recommend", {"radius": "1cm..2cm", "bins": "2.5"}, "bins"),
    ("recommend", {"radius": "1cm..2cm", "bins": "0"}, "bins"),
    ("recommend", {"material": "unobtainium"}, "material"),
    ("recommend", {"wall": True, "wall_material": "nope"}, "wall_material"),
    ("recommend", {"density": "-5"}, "density"),
    ("recommend", {"youngs_modulus": "210 m"}, "youngs_modulus"),
    ("recommend", {"poisson_ratio": "0.7"}, "poisson_ratio"),
    ("recommend", {"restitution": "1.5"}, "restitution"),
    ("recommend", {"friction": "-1"}, "friction"),
    ("recommend", {"model": "spring"}, "model"),
    ("recommend", {"law": "spring"}, "law"),
    ("recommend", {"stiffness": "2e7 N/m"}, "stiffness"),
    ("recommend", {"model": "linear", "stiffness": "-1"}, "stiffness"),
    ("recommend", {"model": "linear", "stiffness": "2e7", "stiffness_rule": "rayleigh"}, "stiffness_rule"),
    ("recommend", {"characteristic_velocity": "2"}, "characteristic_velocity"),
    ("recommend", {"integrator": "rk4"}, "integrator"),
    ("recommend", {"damping": "heavy"}, "damping"),
    ("recommend", {"phase": "best"}, "phase"),
    ("recommend", {"phase": "1.5"}, "phase"),
    ("recommend", {"metric": "speed"}, "metric"),
    ("recommend", {"speeds": "0"}, "speeds"),
    ("recommend", {"speeds": "2.5"}, "speeds"),
    ("recommend", {"phases": "100000"}, "phases"),
    # recommend: the shape of the request
    ("recommend", {"no_tension": "yes"}, "no_tension"),
    ("recommend", {"wall": 1}, "wall"),
    ("recommend", {"raduis": "1cm"}, "raduis"),
    ("recommend", {"config": "/etc/passwd"}, "config"),
    ("recommend", {"json": True}, "json"),
    ("recommend", {"target_error": ["5%", "6%"]}, "target_error"),
    ("recommend", {"target_error": True}, "target_error"),
    ("recommend", {"target_error": {"a": 1}}, "target_error"),
    ("recommend", {"radius": [["1cm"]]}, "radius"),
    ("recommend", {"model": "linear", "law": "linear"}, "law"),
    ("recommend", {"target_error": "x" * 2000}, "target_error"),
    ("recommend", b'{"velocity": Infinity}', "velocity"),
    ("recommend", b"not json", "request"),
    ("recommend", b"[1, 2]", "request"),
    # collide
    ("collide", {}, "dt"),
    ("collide", {"dt": "2us", "dt_fraction": "0.01"}, "dt"),
    ("collide", {"dt": "-1us"}, "dt"),
    ("collide", {"dt_fraction": "0.01", "radius": ["1cm", "2cm"]}, "radius"),
    ("collide", {"dt_fraction": "0.01", "radius_b": "1cm", "wall": True}, "radius_b"),
    ("collide", {"dt_fraction": "0.01", "phase": "worst"}, "phase"),
    ("collide", {"dt_fraction": "0.01", "dt_basis": "bogus"}, "dt_basis"),
    ("collide", {"dt_fraction": "0.01", "initial_gap": "1 kg"}, "initial_gap"),
    ("collide", {"dt_fraction": "0.01", "trace": "/tmp/x.csv"}, "trace"),
    ("collide", {"dt_fraction": "0.01", "velocity": "fast"}, "velocity"),
    # check
    ("check", {}, "script"),
    ("check", {"script": 5}, "script"),
    ("check", {"script": "timestep abc\n"}, "script"),
    ("check", {"script": "\x00\x01binary"}, "script"),
    ("check", {"script": BASE, "radius": "2mm"}, "radius"),
    ("check", {"script": BASE, "velocity": "x"}, "velocity"),
    ("check", {"script": BASE, "var": "x"}, "var"),
    ("check", {"script": BASE, "metric": "speed"}, "metric"),   # check takes --metric, a bad name is refused
    ("check", {"script": BASE, "target_error": "5"}, "target_error"),
]


@pytest.mark.parametrize("command, request_body, field", BAD, ids=[f"{c}-{f}-{i}" for i, (c, _, f) in enumerate(BAD)])
def test_bad_input_is_a_400_naming_the_field(server, command, request_body, field):
    if isinstance(request_body, bytes):
        status, _, body, text = server.post(f"/api/{command}", raw=request_body)
    else:
        status, _, body, text = server.post(f"/api/{command}", request_body)
    assert status == 400, text
    assert body["field"] == field
    named = body["error"].startswith("in.liggghts") if field == "script" and "script" not in body["error"] else field in body["error"]
    assert named and body["exit_code"] == 2
    assert "Traceback" not in text and "/tmp/demdt-serve" not in text


def test_a_value_error_has_the_cli_message(server, cli_error):
    _, _, body, _ = server.post("/api/recommend", {"law": "linear", "stiffness": "2e7", "stiffness_rule": "rayleigh"})
    assert body["cli_message"] == cli_error("recommend", "--law", "linear", "--stiffness", "2e7",
                                            "--stiffness-rule", "rayleigh")


def test_a_loopback_server_answers_only_to_loopback_host_names(server):
    import http.client
    from urllib.parse import urlsplit

    u = urlsplit(server.url)
    for host, expected in ((f"evil.example:{u.port}", 403), (f"localhost:{u.port}", 200)):
        conn = http.client.HTTPConnection(u.hostname, u.port, timeout=30)
        conn.request("POST", "/api/recommend", body="{}", headers={"Host": host})
        resp = conn.getresponse()
        body = json.loads(resp.read())
        conn.close()
        assert resp.status == expected, body
        assert ("not served" in body["error"]) if expected == 403 else body["status"] == "ok"
