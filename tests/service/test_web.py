"""The page and the offline docs as files and routes (no browser): every asset the
page and the docs name is served from the package, nothing points off the machine,
and the vendored libraries are the ones their README pins."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from service_helpers import InProcess

from gridpilot.service.web import STATIC

pytest_plugins = ["service_fixtures"]

#: An absolute URL to another host, in markup or code.
EXTERNAL = re.compile(r"""(?:src|href)\s*=\s*["']?(?:https?:)?//""", re.IGNORECASE)


def _imports(module: Path) -> list[str]:
    text = module.read_text(encoding="utf-8")
    return re.findall(r"""(?:from\s+|import\s*\()["'](\.{1,2}/[^"']+)["']""", text)


def test_index_and_every_asset_it_names_are_served(client: InProcess) -> None:
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert not EXTERNAL.search(page.text)
    assets = re.findall(r"""(?:src|href)="(/static/[^"]+)\"""", page.text)
    assert "/static/js/main.js" in assets
    for asset in assets:
        assert client.get(asset).status_code == 200, asset


def test_every_module_import_resolves_to_a_shipped_file() -> None:
    modules = sorted((STATIC / "js").glob("*.js"))
    assert {m.name for m in modules} >= {"main.js", "plan.js", "navigate.js", "bench.js"}
    for module in modules:
        for target in _imports(module):
            assert (module.parent / target).resolve().is_file(), (module.name, target)


@pytest.mark.parametrize(
    ("path", "assets"),
    [
        ("/docs", ["swagger-ui/swagger-ui-bundle.js", "swagger-ui/swagger-ui.css"]),
        ("/redoc", ["redoc/redoc.standalone.js"]),
    ],
    ids=["swagger-ui", "redoc"],
)
def test_docs_pages_use_only_local_assets(client: InProcess, path: str, assets: list[str]) -> None:
    page = client.get(path)
    assert page.status_code == 200
    assert not EXTERNAL.search(page.text), re.findall(r"https?://\S+", page.text)
    for asset in assets:
        assert f"/static/vendor/{asset}" in page.text
        assert client.get(f"/static/vendor/{asset}").status_code == 200
    assert "openapi.json" in page.text


def test_vendored_libraries_match_their_readme_and_keep_their_licences() -> None:
    vendor = STATIC / "vendor"
    readme = (vendor / "README.md").read_text(encoding="utf-8")
    script = (vendor.parents[3] / "scripts" / "vendor_web.sh").read_text(encoding="utf-8")
    for folder, package in (("swagger-ui", "swagger-ui-dist"), ("redoc", "redoc"),
                            ("uplot", "uplot")):  # fmt: skip
        (version,) = re.findall(rf"`{re.escape(package)}` \| ([\d.]+)", readme)
        assert f"{package}@{version}" in script, package
        assert (vendor / folder / "LICENSE").is_file()
    head = (vendor / "uplot" / "uPlot.esm.js").read_text(encoding="utf-8")[:400]
    assert "1.6.32" in head


def test_claims_route(client: InProcess) -> None:
    missing = client.get("/v1/benchmarks/claims", params={"sweep": 987654})
    assert missing.status_code == 404
    assert "no sweep 987654" in missing.json()["detail"]
    assert client.get("/v1/benchmarks/claims").status_code == 422


def test_no_vendored_file_loads_from_a_cdn() -> None:
    redoc = (STATIC / "vendor" / "redoc" / "redoc.standalone.js").read_text(encoding="utf-8")
    assert "cdn.redoc.ly" not in redoc
