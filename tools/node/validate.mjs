// validate.mjs: runs the Khronos glTF-Validator (npm package gltf-validator,
// installed into tools/node/node_modules by scripts/setup.sh) over each
// .gltf/.glb named on the command line.
//
//   node tools/node/validate.mjs FILE...
//
// Prints one line per issue ("FILE: SEVERITY CODE POINTER: message") and one
// summary line per file. Exit status: 0 when no file has an error or a warning
// (infos and hints are allowed), 1 when any has, 2 on a usage error or a file
// that cannot be read.
import fs from 'node:fs/promises';
import path from 'node:path';
import process from 'node:process';
import validator from 'gltf-validator';

const SEVERITY = ['error', 'warning', 'info', 'hint'];

function usage(out) {
  out.write('usage: node tools/node/validate.mjs FILE.gltf|FILE.glb...\n' +
            'Validates each file with the Khronos glTF-Validator ' + validator.version() + '.\n' +
            'Exit 0: no errors and no warnings; 1: some file has one; 2: usage error.\n');
}

async function validateFile(file) {
  let bytes;
  try {
    bytes = new Uint8Array(await fs.readFile(file));
  } catch (e) {
    process.stderr.write(`${file}: cannot read: ${e.message}\n`);
    return null;
  }
  const dir = path.dirname(path.resolve(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,          // report every issue, not only the first hundred
    writeTimestamp: false,
    // Buffers and images are resolved relative to the glTF itself, as a
    // loader would; data: URIs never reach this function.
    externalResourceFunction: (uri) =>
      fs.readFile(path.resolve(dir, decodeURIComponent(uri)))
        .then((b) => new Uint8Array(b)),
  });
  const issues = report.issues;
  for (const m of issues.messages) {
    const sev = SEVERITY[m.severity] ?? String(m.severity);
    const where = m.pointer ? ` ${m.pointer}` : (m.offset !== undefined ? ` @${m.offset}` : '');
    process.stdout.write(`${file}: ${sev} ${m.code}${where}: ${m.message}\n`);
  }
  const ok = issues.numErrors === 0 && issues.numWarnings === 0;
  process.stdout.write(`${file}: ${ok ? 'OK' : 'FAILED'}: ${issues.numErrors} errors, ` +
                       `${issues.numWarnings} warnings, ${issues.numInfos} infos, ` +
                       `${issues.numHints} hints\n`);
  return ok;
}

async function main(argv) {
  if (argv.length === 0) {
    usage(process.stderr);
    return 2;
  }
  if (argv[0] === '--help' || argv[0] === '-h') {
    usage(process.stdout);
    return 0;
  }
  let failed = 0, unreadable = 0;
  for (const file of argv) {
    if (file.startsWith('-')) {
      process.stderr.write(`validate.mjs: unknown option ${file}\n`);
      usage(process.stderr);
      return 2;
    }
    const ok = await validateFile(file);
    if (ok === null) unreadable++;
    else if (!ok) failed++;
  }
  if (argv.length > 1) {
    process.stdout.write(`${argv.length - failed - unreadable} of ${argv.length} files clean\n`);
  }
  if (unreadable > 0) return 2;
  return failed > 0 ? 1 : 0;
}

main(process.argv.slice(2)).then(
  (code) => { process.exitCode = code; },
  (e) => { process.stderr.write(`validate.mjs: ${e && e.message ? e.message : e}\n`); process.exitCode = 1; });
