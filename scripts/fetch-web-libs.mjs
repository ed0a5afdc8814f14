// The dashboard's runtime libraries (the lock file's non-dev packages:
// uPlot, KaTeX and KaTeX's one dependency) into web/node_modules, for
// ./scripts/demo on a machine without npm: Debian's npm is some 375 packages,
// about 90 s of apt, for three tarballs. Each tarball is checked against the
// integrity that web/package-lock.json records before it is unpacked; the
// layout is npm's, so a later `npm ci` (./scripts/test) simply replaces it.
//   node scripts/fetch-web-libs.mjs WEB_DIR
// The registry: $npm_config_registry, else npm's default.
import { createHash } from 'node:crypto';
import { execFileSync } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const web = path.resolve(process.argv[2] || 'web');
const registry = (process.env.npm_config_registry || process.env.NPM_CONFIG_REGISTRY || 'https://registry.npmjs.org').replace(/\/$/, '');
const lock = JSON.parse(readFileSync(path.join(web, 'package-lock.json'), 'utf8'));

const wanted = Object.entries(lock.packages)
  .filter(([where, p]) => where.startsWith('node_modules/') && !p.dev)
  .map(([where, p]) => ({ where, name: where.slice('node_modules/'.length), version: p.version, integrity: p.integrity }));

const tmp = mkdtempSync(path.join(os.tmpdir(), 'usv-web-libs-'));
try {
  for (const p of wanted) {
    const [algorithm, expected] = (p.integrity || '').split('-');
    if (algorithm !== 'sha512' || !expected) throw new Error(`${p.name}: the lock file has no sha512 integrity`);
    const base = p.name.split('/').pop();  // a scoped name's tarball is named without its scope
    const url = `${registry}/${p.name}/-/${base}-${p.version}.tgz`;
    const res = await fetch(url);
    if (!res.ok) throw new Error(`${p.name}@${p.version}: ${url} answered ${res.status}`);
    const bytes = Buffer.from(await res.arrayBuffer());
    const actual = createHash('sha512').update(bytes).digest('base64');
    if (actual !== expected) throw new Error(`${p.name}@${p.version}: the tarball does not match the lock file's integrity`);
    const file = path.join(tmp, `${base}.tgz`);
    writeFileSync(file, bytes);
    const dest = path.join(web, p.where);
    rmSync(dest, { recursive: true, force: true });
    mkdirSync(dest, { recursive: true });
    execFileSync('tar', ['-xzf', file, '-C', dest, '--strip-components=1', '--no-same-owner']);
    console.log(`fetch-web-libs: ${p.name}@${p.version}`);
  }
} catch (e) {
  console.error(`fetch-web-libs: ${e.message}`);
  process.exitCode = 1;
} finally {
  rmSync(tmp, { recursive: true, force: true });
}
