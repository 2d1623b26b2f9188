#!/usr/bin/env bash
# Export the built-in Cornell box as .glb and check it with the Khronos glTF validator
# (https://github.com/KhronosGroup/glTF-Validator, npm package gltf-validator).
# Needs node and npm (the validator is installed into a scratch folder, not the repo);
# not part of CI. Exit status 0 when the validator reports no errors.
#
#   scripts/validate-gltf.sh [EXPORT ARGS...]   e.g. --elements 4000, or builtin:interior:1
#                                               --solver hierarchical (about 90 s)
set -euo pipefail
cd "$(dirname "$0")/.."
command -v node >/dev/null && command -v npm >/dev/null || {
  echo "validate-gltf: needs node and npm" >&2
  exit 2
}
work="$(mktemp -d "${TMPDIR:-/tmp}/radiosity-gltf-validate.XXXXXX")"
trap 'rm -rf "$work"' EXIT
cargo build --release --locked -p radiosity-cli
bin="${CARGO_TARGET_DIR:-target}/release/radiosity"
"$bin" export --elements 1000 "$@" -o "$work/cornell.glb"
npm install --silent --no-audit --no-fund --prefix "$work/npm" gltf-validator >/dev/null
cat >"$work/validate.js" <<'JS'
const fs = require('fs');
const validator = require(process.argv[2]);
(async () => {
  let failed = false;
  for (const file of process.argv.slice(3)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)));
    const i = report.issues;
    console.log(`${file}: ${i.numErrors} errors, ${i.numWarnings} warnings, ` +
                `${i.numInfos} infos, ${i.numHints} hints (validator ${report.validatorVersion})`);
    for (const m of i.messages) {
      console.log(`  [severity ${m.severity}] ${m.code} ${m.pointer || ''}: ${m.message}`);
    }
    if (i.numErrors > 0) failed = true;
  }
  process.exit(failed ? 1 : 0);
})().catch((e) => { console.error(e); process.exit(2); });
JS
node "$work/validate.js" "$work/npm/node_modules/gltf-validator" "$work"/*.glb
