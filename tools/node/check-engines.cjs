// check-engines.cjs [NODE_VERSION]: every package in package-lock.json whose
// "engines.node" range excludes NODE_VERSION is printed; exit 1 if any is
// required (optional ones, such as other platforms' prebuilt binaries, are
// noted: npm skips them). NODE_VERSION defaults to the lowest
// version package.json's own "engines.node" allows (Debian 12's Node.js), so
// a developer on a newer Node.js still finds pins that Debian's would reject.
// scripts/setup.sh runs it with the running node's version; ctest
// (npm_engines) with the default.
'use strict';
const fs = require('fs');
const path = require('path');
const here = __dirname;
let semver;
try {
  semver = require(path.join(here, 'node_modules', 'semver'));
} catch (e) {
  process.stderr.write('check-engines: ' + path.join(here, 'node_modules', 'semver') +
                       ' not found: run bash scripts/setup.sh\n');
  process.exit(2);
}
const pkg = JSON.parse(fs.readFileSync(path.join(here, 'package.json'), 'utf8'));
const lock = JSON.parse(fs.readFileSync(path.join(here, 'package-lock.json'), 'utf8'));
const want = process.argv[2] || semver.minVersion(pkg.engines.node).version;
let bad = 0, checked = 0;
for (const [where, p] of Object.entries(lock.packages || {})) {
  if (!where) continue;
  const range = p.engines && p.engines.node;
  if (!range) continue;
  checked++;
  if (semver.satisfies(want, range)) continue;
  const name = where.replace(/^.*node_modules\//, '');
  if (p.optional) {
    console.log(`note: optional ${name}@${p.version} wants node ${range} (not ${want})`);
    continue;
  }
  console.log(`${where}: ${name}@${p.version} needs node ${range}, not ${want}`);
  bad++;
}
console.log(`check-engines: ${checked} packages with engines, ${bad} exclude node ${want}`);
process.exit(bad ? 1 : 0);
