#!/usr/bin/env bash
# Refresh the browser libraries in service/web/static/vendor/ from the npm registry
# (pinned versions; see the README there). Needs npm; the package itself never does.
set -euo pipefail
cd "$(dirname "$0")/.."
dest=service/web/static/vendor
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fetch() {  # fetch NAME@VERSION -> $work/NAME/package
    local spec=$1 name=${1%@*}
    mkdir -p "$work/$name"
    (cd "$work/$name" && npm pack -q "$spec" >/dev/null && tar xzf ./*.tgz)
}
fetch swagger-ui-dist@5.36.0
fetch redoc@2.5.4
fetch uplot@1.6.32
s=$work/swagger-ui-dist/package r=$work/redoc/package u=$work/uplot/package
cp "$s"/{swagger-ui-bundle.js,swagger-ui-bundle.js.LICENSE.txt,swagger-ui.css,favicon-32x32.png,LICENSE,NOTICE} "$dest/swagger-ui/"
cp "$r"/bundles/{redoc.standalone.js,redoc.standalone.js.LICENSE.txt} "$r/LICENSE" "$dest/redoc/"
# ReDoc's sidebar credit loads its logo from a CDN; an empty data: image instead
# (its onError handler then hides it), so the docs ask nothing of the network.
sed -i 's#src:"https://cdn.redoc.ly/redoc/logo-mini.svg"#src:"data:,"#' "$dest/redoc/redoc.standalone.js"
grep -q 'src:"data:,"' "$dest/redoc/redoc.standalone.js"
cp "$u"/dist/{uPlot.esm.js,uPlot.min.css} "$u/LICENSE" "$dest/uplot/"
echo "vendored into $dest"
