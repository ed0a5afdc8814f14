// The dashboard in real headless Chromium (Debian's), driven by playwright-core,
// against a usv-server started here on a free loopback port.
//   USV_SERVER=build/bin/usv-server USV_WEB=web node --test tests/web/
import { after, afterEach, before, describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawn } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import { createRequire } from 'node:module';
import path from 'node:path';

const root = path.resolve(path.dirname(new URL(import.meta.url).pathname), '../..');
const web = path.resolve(process.env.USV_WEB || path.join(root, 'web'));
const serverBin = path.resolve(process.env.USV_SERVER || path.join(root, 'build/bin/usv-server'));
const artifacts = process.env.USV_ARTIFACTS || path.join(root, 'test-artifacts');
const snapshotBin = path.resolve(process.env.USV_SNAPSHOT || path.join(root, 'build/bin/usv-snapshot'));
const { chromium } = createRequire(path.join(web, 'package.json'))('playwright-core');

let server, port, base, browser;

// stateDir: the journal's directory, or none (the sessions end with the server).
function startServer(fixedPort = 0, stateDir = 'none') {
  return new Promise((resolve, reject) => {
    const child = spawn(serverBin, ['--host', '127.0.0.1', '--port', String(fixedPort), '--web', web, '--state-dir', stateDir],
                        { stdio: ['ignore', 'pipe', 'inherit'] });
    let out = '';
    child.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/serving http:\/\/127\.0\.0\.1:(\d+)\//);
      if (m) resolve({ child, port: Number(m[1]) });
    });
    child.on('exit', (code) => reject(new Error(`server exited with ${code}`)));
    setTimeout(() => reject(new Error('server did not start')), 10000);
  });
}

function stopServer(child) {
  return new Promise((resolve) => {
    if (child.exitCode !== null) return resolve();
    child.once('exit', resolve);
    child.kill('SIGTERM');  // our own child, by its handle
  });
}

// Every page reports what its Content-Security-Policy refused (the server
// sends the policy on every answer; Chromium logs each refusal); afterEach
// fails the test on any of it.
const openPages = new Set();
const cspViolations = [];
async function openPage(url, viewport = { width: 1280, height: 720 }) {
  const page = await browser.newPage({ viewport });
  openPages.add(page);
  page.on('close', () => openPages.delete(page));
  page.on('console', (m) => { if (/Content Security Policy/i.test(m.text())) cspViolations.push(m.text()); });
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => document.querySelector('[data-testid=session-id]').textContent &&
    document.getElementById('sim-time').textContent !== '' && document.getElementById('param-chi').value !== '');
  return { page, errors };
}

// Clicks what downloads a file and answers the file's text.
async function downloaded(page, selector) {
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click(selector)]);
  return (await (await dl.createReadStream()).toArray()).join('');
}

const simTime = async (page) => Number(await page.textContent('#sim-time'));
// What the page shows, read as a user would (its elements, their test ids):
// the session's id, and the values the page's link carries (the parameters
// in force that differ from their defaults, and the comparison).
const sessionId = (page) => page.textContent('[data-testid=session-id]');
const linked = (page) => Object.fromEntries(new URL(page.url()).searchParams);
// Waits until the page's link says `key` is `value` (a parameter's text as the link writes it).
const linkSays = (page, key, value, timeout = 5000) =>
  page.waitForFunction(([k, v]) => new URL(location.href).searchParams.get(k) === v, [key, String(value)], { timeout });
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
// What a plot says of itself on its element: its series by column name, which
// are shown, how many points it draws and from when, whether it is on the screen.
const PLOT_IDS = ['plot-heading', 'plot-rate', 'plot-error', 'plot-eso', 'plot-rudder', 'plot-terms', 'plot-lemma2', 'plot-lemma3'];
const plotsSay = (page) => page.evaluate((ids) => ids.map((id) => {
  const d = document.getElementById(id).dataset, words = (t) => (t ? t.split(' ') : []);
  return { id, cols: words(d.series), shown: words(d.shown), points: Number(d.points), from: d.from === '' ? NaN : Number(d.from), onScreen: d.onScreen === 'true' };
}), PLOT_IDS);
const plotPoints = (page, id) => page.evaluate((i) => Number(document.getElementById(i).dataset.points), id);
// The samples behind the plots, as the page's "Export samples (CSV)" saves them: columns of numbers.
async function samples(page) {
  const [head, ...lines] = (await downloaded(page, '#btn-export-csv')).trim().split('\n');
  const names = head.split(','), cols = Object.fromEntries(names.map((n) => [n, []]));
  for (const line of lines) line.split(',').forEach((v, i) => cols[names[i]].push(Number(v)));
  return cols;
}
// The scene the ship's canvas shows, as the page writes it on the canvas.
const shownScene = async (page) => JSON.parse(await page.getAttribute('#ship', 'data-scene'));
const getSession = async (id) => (await fetch(`${base}/api/sessions/${id}`)).json();
// axe-core's WCAG 2.1 A/AA rules on the page as it stands: no violation, and the rules really ran.
async function axeAudit(page, label) {
  const axeSource = readFileSync(createRequire(path.join(web, 'package.json')).resolve('axe-core/axe.min.js'), 'utf8');
  await page.evaluate(axeSource);  // through the debugger protocol: the page's CSP does not apply
  const result = await page.evaluate(() => window.axe.run(document, {
    runOnly: { type: 'tag', values: ['wcag2a', 'wcag2aa', 'wcag21a', 'wcag21aa'] },
  }));
  const found = result.violations.map((v) => `${label}: ${v.id} (${v.impact}): ` +
    v.nodes.slice(0, 3).map((n) => `${n.target.join(' ')} ${n.failureSummary.replace(/\s+/g, ' ')}`).join(' | '));
  assert.deepEqual(found, []);
  assert.ok(result.passes.length > 20, `${label}: axe ran ${result.passes.length} passing rules`);
}

before(async () => {
  ({ child: server, port } = await startServer());
  base = `http://127.0.0.1:${port}`;
  browser = await chromium.launch({
    executablePath: '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--disable-quic', '--no-first-run'],
  });
  mkdirSync(artifacts, { recursive: true });
});

after(async () => {
  if (browser) await browser.close();
  if (server) await stopServer(server);
});

describe('dashboard', () => {
  afterEach(async () => {
    for (const p of [...openPages]) await p.close();  // a failed test leaves none running
    const violations = cspViolations.splice(0);
    assert.deepEqual(violations, [], 'Content-Security-Policy violations');
  });

  it('loads without console errors, plots receive data and sim-time advances', async () => {
    const { page, errors } = await openPage(`${base}/`, { width: 1280, height: 2600 });  // every plot on the screen
    const t1 = await simTime(page);
    await sleep(1500);
    const t2 = await simTime(page);
    assert.ok(t2 > t1 + 0.8, `sim-time ${t1} -> ${t2}`);
    const points = (await plotsSay(page)).map((p) => p.points);
    assert.equal(points.length, 8);
    // The six open plots are drawn; the lemmas' two wait, folded away, until opened.
    for (const n of points.slice(0, 6)) assert.ok(n > 100, `a plot has ${n} points`);
    assert.deepEqual(points.slice(6), [0, 0]);
    await page.click('#lemmas-title');
    // They draw from the settling time (10 s) on: nothing yet at 1x, then the axis starts there.
    await page.selectOption('#time-scale', '10');
    await page.waitForFunction(() => Number(document.getElementById('plot-lemma2').dataset.points) > 100, null, { timeout: 15000 });
    await page.waitForFunction(() => Number(document.getElementById('plot-lemma3').dataset.points) > 100);
    const lemma2 = (await plotsSay(page))[6];
    assert.ok(lemma2.from >= 10, `the lemma plot starts at ${lemma2.from} s`);
    assert.ok(Number(await page.textContent('#executions-q-tau')) > 0);
    await page.screenshot({ path: path.join(artifacts, 'dashboard.png'), fullPage: true });
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('changing param-chi reaches the server and changes what the stream carries', async () => {
    const { page } = await openPage(`${base}/`);
    const id = await sessionId(page);
    await page.fill('#param-chi', '0.05');
    await page.press('#param-chi', 'Enter');
    await linkSays(page, 'chi', 0.05);
    assert.equal((await getSession(id)).params.chi, 0.05);
    await sleep(800);
    // The newest streamed Q(psi) values lie on the new 0.05 grid.
    const levels = (await samples(page)).q_psi.slice(-20).map((q) => q / 0.05);
    assert.ok(levels.length > 5);
    for (const l of levels) assert.ok(Math.abs(l - Math.round(l)) < 1e-9, `Q(psi)/0.05 = ${l}`);
    assert.match(page.url(), /chi=0.05/);  // the link reproduces the setup
    await page.close();
  });

  it('chi moves all three channels; a channel moved on its own is shown unlinked', async () => {
    const { page, errors } = await openPage(`${base}/`);
    const id = await sessionId(page);
    await page.fill('#param-chi', '0.01');
    await page.press('#param-chi', 'Enter');
    await linkSays(page, 'chi', 0.01);
    let p = (await getSession(id)).params;
    assert.deepEqual([p.chi_psi, p.chi_r, p.chi_tau], [0.01, 0.01, 0.01]);
    await page.click('#group-channels-box summary');
    assert.match(await page.textContent('#link-chi_tau'), /follows chi/);
    await page.fill('#param-chi_tau', '0');
    await page.press('#param-chi_tau', 'Enter');
    await linkSays(page, 'chi_tau', 0);
    p = (await getSession(id)).params;
    assert.deepEqual([p.chi_psi, p.chi_r, p.chi_tau], [0.01, 0.01, 0]);
    assert.match(await page.textContent('#link-chi_tau'), /unlinked/);
    assert.match(await page.textContent('#link-chi_psi'), /follows chi/);
    // The channel table shows bits beside messages, and the chatter panel names a term.
    await page.waitForFunction(() => Number(document.getElementById('bits-fixed-q-psi').textContent) > 0);
    await page.waitForFunction(() => /moved τ most/.test(document.getElementById('chatter-sentence').textContent));
    assert.match(await page.textContent('#sens-psi'), /^[0-9.e-]+$/);
    // A preset of the count claim: only the input quantized.
    await page.selectOption('#preset', 'count-c');
    await page.waitForFunction(() => { const q = new URL(location.href).searchParams; return q.get('chi_psi') === '0' && !q.has('chi_tau'); });  // chi_tau at its default, 0.002
    p = (await getSession(id)).params;
    assert.deepEqual([p.chi_psi, p.chi_r, p.chi_tau], [0, 0, 0.002]);
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('the lemmas, drawn: (42) holds and the sampled loop exceeds Lemma 2, each badge says so', async () => {
    const { page, errors } = await openPage(`${base}/`, { width: 1280, height: 2600 });
    await page.selectOption('#time-scale', '10');
    await page.click('#lemmas-title');
    await page.waitForFunction(() => Number(document.getElementById('sim-time').textContent) > 14, null, { timeout: 15000 });
    await page.waitForFunction(() => /holds|exceeded/.test(document.getElementById('badge-lemma3').textContent));
    assert.match(await page.textContent('#badge-lemma3'), /\(42\): holds/);
    assert.match(await page.textContent('#badge-xbar2'), /\(36\): holds/);
    assert.match(await page.textContent('#badge-lemma2'), /Lemma 2: exceeded/);
    const width = await page.evaluate(() => document.getElementById('plot-lemma2').querySelector('canvas').width);
    assert.ok(width > 350, `the opened plot is laid out to its panel (${width} px)`);
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('an out-of-range value shows the server error and changes nothing', async () => {
    const { page } = await openPage(`${base}/`);
    const id = await sessionId(page);
    const before = (await getSession(id)).params_version;
    await page.fill('#param-chi', '5');
    await page.press('#param-chi', 'Enter');
    await page.waitForFunction(() => document.getElementById('error-chi').textContent.length > 0);
    assert.match(await page.textContent('#error-chi'), /chi/);
    assert.equal(await page.inputValue('#param-chi'), '0.002');  // back to the value in force
    const s = await getSession(id);
    assert.equal(s.params.chi, 0.002);
    assert.equal(s.params_version, before);
    await page.close();
  });

  it('a real hull: choosing the frigate sets its keys, and a reset starts its course change', async () => {
    const { page, errors } = await openPage(`${base}/`);
    const id = await sessionId(page);
    await page.click('#group-advanced-box summary');
    await page.selectOption('#param-ship', 'frigate-9');
    await linkSays(page, 'ship', 'frigate-9');
    const d = (await getSession(id));
    // MSS's frigate at 9 m/s, in degrees (docs/MODEL.md, section 15), and its manoeuvre.
    assert.equal(d.params.K, 0.18);
    assert.equal(d.params.T, 27);
    assert.equal(d.params.rudder_time_constant, 1);
    assert.equal(d.params.scenario, 'course-change');
    assert.equal(await page.inputValue('#param-T'), '27');
    // The start (psi0, r0) and the run length wait for a reset.
    assert.match(await page.textContent('#pending'), /psi0 = 0/);
    await page.click('#btn-reset');
    await page.waitForFunction(() => document.getElementById('pending').hidden);
    const after = await getSession(id);
    assert.equal(after.params.psi0, 0);
    assert.ok(Math.abs(after.sample.psi) < 1, `the frigate starts on course 0 (psi ${after.sample.psi})`);
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('pause stops sim-time and reset returns it to 0', async () => {
    const { page } = await openPage(`${base}/`);
    await sleep(1200);
    await page.click('#btn-pause');
    await page.waitForFunction(() => document.getElementById('status').textContent === 'paused');
    const t1 = await simTime(page);
    await sleep(700);
    assert.equal(await simTime(page), t1);
    assert.equal(await page.textContent('#btn-pause'), 'Resume');
    await page.click('#btn-step');
    await page.waitForFunction((t) => Number(document.getElementById('sim-time').textContent) > t, t1);
    await page.click('#btn-pause');  // resume
    await sleep(500);
    const t2 = await simTime(page);
    assert.ok(t2 > t1);
    await page.click('#btn-reset');
    await page.waitForFunction(() => Number(document.getElementById('sim-time').textContent) < 0.5);
    await page.close();
  });

  it('follow mode shows another session read-only and cannot change it', async () => {
    const { page: owner } = await openPage(`${base}/`);
    const id = await sessionId(owner);
    const { page, errors } = await openPage(`${base}/?session=${id}`);
    assert.ok(await page.isVisible('#follow-banner'));
    assert.match(await page.textContent('#follow-banner'), /read-only/);
    for (const sel of ['#param-chi', '#slider-chi', '#btn-pause', '#btn-reset', '#scenario']) {
      assert.ok(await page.isDisabled(sel), `${sel} is disabled`);
    }
    const t1 = await simTime(page);
    await sleep(800);
    assert.ok((await simTime(page)) > t1);  // it watches the live run
    assert.deepEqual(errors, []);
    // (Chromium logs the refused request below as a console error: checked before it.)
    const status = await page.evaluate(async (sid) => (await fetch(`/api/sessions/${sid}/params`, {
      method: 'PATCH', headers: { 'Content-Type': 'application/json' }, body: '{"chi": 0.1}' })).status, id);
    assert.equal(status, 401);
    assert.equal((await getSession(id)).params.chi, 0.002);
    // The owner's change shows up in the follower.
    await owner.fill('#param-c1', '2.5');
    await owner.press('#param-c1', 'Enter');
    await page.waitForFunction(() => document.getElementById('param-c1').value === '2.5', null, { timeout: 5000 });  // a follower's fields show the values in force
    await page.close();
    await owner.close();
  });

  it('every control has a label, and the page fits a phone', async () => {
    const { page } = await openPage(`${base}/`, { width: 390, height: 844 });
    const unlabeled = await page.evaluate(() => [...document.querySelectorAll('input, select, button')]
      .filter((el) => !(el.labels && el.labels.length) && !el.getAttribute('aria-label') && !el.textContent.trim())
      .map((el) => el.id || el.outerHTML.slice(0, 60)));
    assert.deepEqual(unlabeled, []);
    const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
    assert.ok(overflow <= 1, `page is ${overflow}px wider than the phone`);
    // The keyboard reaches the controls.
    await page.focus('#param-chi');
    await page.keyboard.press('Tab');
    assert.equal(await page.evaluate(() => document.activeElement.id), 'channels-toggle');  // the per-channel disclosure
    await page.keyboard.press('Tab');
    assert.equal(await page.evaluate(() => document.activeElement.id), 'slider-c1');
    await page.screenshot({ path: path.join(artifacts, 'dashboard-phone.png'), fullPage: true });
    await page.close();
  });

  it('measures main-thread busy time with all plots at the 60 s window', async () => {
    // Tall enough that every plot is on the screen and redrawn (off-screen ones are not).
    const { page } = await openPage(`${base}/`, { width: 1280, height: 2600 });
    await page.selectOption('#time-scale', '10');   // fill the 60 s window quickly (the stream keeps ~250 samples per sim second)
    await page.selectOption('#window', '60');
    await page.waitForFunction(() => Number(document.getElementById('sim-time').textContent) > 62, null, { timeout: 20000 });
    await page.selectOption('#time-scale', '1');
    await sleep(500);
    const cdp = await page.context().newCDPSession(page);
    await cdp.send('Performance.enable');
    const metric = async () => Object.fromEntries((await cdp.send('Performance.getMetrics')).metrics.map((m) => [m.name, m.value]));
    // Main-thread busy fraction and redraws per second over 5 s of wall time.
    const measure = async () => {
      const redraws = () => page.evaluate(() => Number(document.getElementById('panel-plots').dataset.redraws));
      const frames0 = await redraws();
      const m0 = await metric();
      await sleep(5000);
      const m1 = await metric();
      const frames1 = await redraws();
      const wall = m1.Timestamp - m0.Timestamp;
      return { busy: (m1.TaskDuration - m0.TaskDuration) / wall, redraws: (frames1 - frames0) / wall, wall };
    };
    const { busy, redraws, wall } = await measure();
    const points = await plotPoints(page, 'plot-heading');
    const visible = (await plotsSay(page)).filter((p) => p.onScreen).length;
    assert.equal(visible, 6, `every open plot is on the screen (the lemmas stay folded): ${JSON.stringify(await plotsSay(page))}`);
    // The same with a comparison over the whole window: every plot then draws its series too.
    await page.click('#cmp-unquantized');
    await page.waitForSelector('#cmp-table:not([hidden])');
    const tSet = await simTime(page);
    await page.selectOption('#time-scale', '10');
    await page.waitForFunction((t) => Number(document.getElementById('sim-time').textContent) > t + 62, tSet, { timeout: 20000 });
    await page.selectOption('#time-scale', '1');
    await sleep(500);
    const compared = await measure();
    const result = { window_s: 60, plots_on_screen: visible, points_per_series: points, main_thread_busy: busy, redraws_per_s: redraws, wall_s: wall,
      with_comparison: { main_thread_busy: compared.busy, redraws_per_s: compared.redraws } };
    writeFileSync(path.join(artifacts, 'dashboard-perf.json'), JSON.stringify(result, null, 2) + '\n');
    console.log('dashboard perf:', JSON.stringify(result));
    const t = (await samples(page)).t;
    const buffered = t.filter((x) => x >= t[t.length - 1] - 60).length;
    result.samples_in_window = buffered;
    assert.ok(buffered > 10000, `60 s of samples behind the plots (${buffered})`);
    assert.ok(points > 500, `the plots draw the window (${points} points after min/max reduction)`);
    assert.ok(busy > 0 && busy < 1);  // measured; the figure itself goes to docs/BENCHMARKS.md
    assert.ok(compared.busy > 0 && compared.busy < 1);
    await page.close();
  });

  // The dashboard's canvas and the OSMesa renderer draw one picture (served
  // by the schema). Anti-aliasing differs (canvas coverage against 4x MSAA),
  // so a pixel counts as different when a channel is off by more than
  // SHIP_TOLERANCE, and at most SHIP_MAX_FRACTION of the pixels may be.
  const SHIP_TOLERANCE = 64;        // of 255
  const SHIP_MAX_FRACTION = 0.001;  // of the canvas
  it('draws the same ship as usv-snapshot, and a 2 degree change of heading or rudder is told apart', async () => {
    const { page, errors } = await openPage(`${base}/`);
    const dir = mkdtempSync(path.join(os.tmpdir(), 'usv-ship-'));
    const scene = { psi: 30, psi_d: 41, rudder: 12, rudder_command: 12, rudder_limit: 35, r: 3,
      trail: [18, 19.5, 21, 22.5, 24, 25.5, 27, 28.5, 30] };
    // The scene goes in as a user's scene file, through the ship panel's file input.
    await page.click('.scene-picker summary');
    const canvasPng = async (sc) => {
      await page.setInputFiles('#scene-file', { name: 'scene.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(sc)) });
      // The file is read asynchronously: wait until the canvas shows every key of it.
      await page.waitForFunction((want) => {
        const shown = JSON.parse(document.getElementById('ship').dataset.scene || '{}');
        return Object.entries(want).every(([k, v]) => JSON.stringify(shown[k]) === JSON.stringify(v)) && (!shown.ghost || want.ghost);
      }, sc, { timeout: 5000 });
      const url = await page.evaluate(() => document.getElementById('ship').toDataURL('image/png'));
      return Buffer.from(url.slice(url.indexOf(',') + 1), 'base64');
    };
    // Pixels beyond the tolerance between the canvas drawing of `drawn` and
    // usv-snapshot's rendering of `scene`.
    let size;
    const differing = async (drawn, reference = scene) => {
      writeFileSync(path.join(dir, 'scene.png'), await canvasPng(drawn));
      size = await page.evaluate(() => [document.getElementById('ship').width, document.getElementById('ship').height]);
      writeFileSync(path.join(dir, 'scene.json'), JSON.stringify(reference));
      let out;
      try {
        out = execFileSync(snapshotBin, ['--scene', path.join(dir, 'scene.json'), '--size', `${size[0]}x${size[1]}`,
        '--compare', dir, '--tolerance', String(SHIP_TOLERANCE), '--max-diff-pixels', '1000000000', '--out', path.join(dir, 'out')],
        { env: { ...process.env, GALLIUM_DRIVER: 'llvmpipe' }, stdio: ['ignore', 'pipe', 'pipe'] }).toString();
      } catch (e) {
        throw new Error(`usv-snapshot failed: ${e.stdout}${e.stderr}`);
      }
      const m = out.match(/\((\d+) pixels beyond tolerance\)/);
      assert.ok(m, out);
      return Number(m[1]) / (size[0] * size[1]);
    };
    try {
      const heading = await differing({ ...scene, psi: scene.psi + 2 });
      const rudder = await differing({ ...scene, rudder: scene.rudder + 2, rudder_command: scene.rudder_command + 2 });
      // The comparison ship, a translucent ghost: the same in both drawings,
      // and told apart when it is missing or 2 degrees off.
      const withGhost = { ...scene, ghost: { psi: 70, rudder: -20 } };
      const ghostSame = await differing(withGhost, withGhost);
      const ghostMissing = await differing(scene, withGhost);
      const ghostHeading = await differing({ ...withGhost, ghost: { psi: 72, rudder: -20 } }, withGhost);
      const ghostRudder = await differing({ ...withGhost, ghost: { psi: 70, rudder: -22 } }, withGhost);
      const same = await differing(scene);  // last: its files stay for a look
      const result = { size, tolerance: SHIP_TOLERANCE, max_fraction: SHIP_MAX_FRACTION, same, heading_plus_2: heading, rudder_plus_2: rudder,
        ghost_same: ghostSame, ghost_missing: ghostMissing, ghost_heading_plus_2: ghostHeading, ghost_rudder_plus_2: ghostRudder };
      console.log('ship comparison:', JSON.stringify(result));
      writeFileSync(path.join(artifacts, 'ship-compare.json'), JSON.stringify(result, null, 2) + '\n');
      assert.ok(same <= SHIP_MAX_FRACTION, `the same scene differs in ${same} of the pixels`);
      assert.ok(heading > SHIP_MAX_FRACTION, `2 degrees of heading differ in only ${heading}`);
      assert.ok(rudder > SHIP_MAX_FRACTION, `2 degrees of rudder differ in only ${rudder}`);
      assert.ok(ghostSame <= SHIP_MAX_FRACTION, `the same ghost differs in ${ghostSame} of the pixels`);
      assert.ok(ghostMissing > SHIP_MAX_FRACTION, `a missing ghost differs in only ${ghostMissing}`);
      assert.ok(ghostHeading > SHIP_MAX_FRACTION, `2 degrees of ghost heading differ in only ${ghostHeading}`);
      assert.ok(ghostRudder > SHIP_MAX_FRACTION, `2 degrees of ghost rudder differ in only ${ghostRudder}`);
      // A bad scene file is refused with its reason and the ship shown stays.
      await page.setInputFiles('#scene-file', { name: 'bad.json', mimeType: 'application/json', buffer: Buffer.from('{"psi": 1, "heading": 2}') });
      await page.waitForFunction(() => /bad\.json: 'heading' is not a scene key/.test(document.getElementById('scene-error').textContent));
      assert.equal((await shownScene(page)).psi, scene.psi);
      // Back to the live ship.
      await page.click('#scene-live');
      await page.waitForFunction((psi) => JSON.parse(document.getElementById('ship').dataset.scene).psi !== psi, scene.psi);
      assert.ok(await page.isHidden('#scene-live'));
      assert.deepEqual(errors, []);
    } finally {
      if (process.env.USV_KEEP_SHIP_DIR) console.log('ship files kept in', dir);
      else rmSync(dir, { recursive: true, force: true });
      await page.close();
    }
  });

  it('the comparison: its series join every plot, its ghost the ship, and the table equals the server\'s numbers', async () => {
    const { page, errors } = await openPage(`${base}/`, { width: 1280, height: 2600 });
    await page.waitForFunction(() => Number(document.getElementById('plot-heading').dataset.points) > 100);
    const series = () => plotsSay(page);
    for (const c of await series()) assert.ok(!c.cols.some((n) => n.startsWith('cmp_')), `${c.id} has no comparison yet`);
    assert.ok(await page.isHidden('#cmp-table'));
    const legendsBefore = await page.locator('.u-legend .u-series').count();

    await page.click('#cmp-unquantized');
    await page.waitForFunction(() => !document.getElementById('cmp-table').hidden &&
      JSON.parse(document.getElementById('ship').dataset.scene || '{}').ghost, null, { timeout: 5000 });
    for (const c of await series()) {
      const cmp = c.cols.filter((n) => n.startsWith('cmp_'));
      assert.ok(cmp.length > 0, `${c.id} draws the comparison`);
      for (const n of cmp) assert.ok(c.cols.includes(n.slice(4)), `${n} beside its main series`);
    }
    assert.ok((await page.locator('.u-legend .u-series').count()) > legendsBefore, 'with legend entries of their own');
    assert.match(await page.getAttribute('#ship', 'aria-label'), /the comparison ship: heading -?\d+\.\d°/);
    // The ghost is the comparison at the sample the ship is drawn at; unquantized, its Q(psi) is its psi.
    const drawn = await shownScene(page);
    const cols = await samples(page);
    const j = cols.psi.lastIndexOf(drawn.psi);
    assert.ok(j >= 0, 'the drawn sample is among the exported ones');
    assert.equal(drawn.ghost.psi, cols.cmp_psi[j]);
    assert.equal(drawn.ghost.rudder, cols.cmp_u[j]);
    assert.equal(cols.cmp_q_psi[j], cols.cmp_psi[j]);
    assert.deepEqual((await getSession(await sessionId(page))).comparison.overrides, { chi: 0 });

    // The table against the server's own numbers: paused, the run holds still,
    // and the table shows the last event's metrics, which are the session's.
    await page.click('#btn-pause');
    await page.waitForFunction(() => document.getElementById('status').textContent === 'paused');
    const tableRows = () => page.evaluate(() => [...document.querySelectorAll('#cmp-rows tr')].map((tr) => ({
      key: tr.dataset.metric, cells: [...tr.querySelectorAll('td')].map((td) => td.textContent) })));
    const close = (x, y) => Math.abs(x - y) <= 5e-4 * Math.max(Math.abs(y), 1e-12);  // 4 significant digits
    const mismatches = (rows, main, cmp) => rows.flatMap(({ key, cells }) => {
      const settled = ['rms_heading_error', 'max_abs_heading_error', 'max_abs_tau'].includes(key);
      if (settled && !main.error_samples) return cells[0] === '–' ? [] : [`${key}: ${cells[0]} before the settling time`];
      const [m, c, d] = cells.map(Number);
      const bad = [];
      if (!close(m, main[key])) bad.push(`${key}: main ${cells[0]} vs the server's ${main[key]}`);
      if (!close(c, cmp[key])) bad.push(`${key}: comparison ${cells[1]} vs the server's ${cmp[key]}`);
      if (!close(d, cmp[key] - main[key])) bad.push(`${key}: difference ${cells[2]}`);
      if (Number.isInteger(main[key]) && m !== main[key]) bad.push(`${key}: ${m} is not the whole ${main[key]}`);
      return bad;
    });
    // The pause's last event may still be on its way: the table has a second to agree.
    let read, bad;
    for (const stop = Date.now() + 3000; ;) {
      const detail = await getSession(await sessionId(page));
      read = { rows: await tableRows(), main: detail.metrics, cmp: detail.comparison.metrics };
      bad = mismatches(read.rows, read.main, read.cmp);
      if (!bad.length || Date.now() > stop) break;
      await sleep(100);
    }
    assert.ok(read.rows.length >= 14);
    assert.deepEqual(bad, []);
    await page.click('#btn-pause');  // resume
    await page.waitForFunction(() => document.getElementById('status').textContent === 'running');
    const q = read.rows.find((r) => r.key === 'executions_q_tau').cells.map(Number);
    assert.ok(q[1] < q[0], 'unquantized, the comparison executes the rudder less often');

    // One control hides and shows every comparison series.
    await page.uncheck('#cmp-show');
    for (const c of await series()) for (const n of c.cols) if (n.startsWith('cmp_')) assert.ok(!c.shown.includes(n), `${n} hidden`);
    await page.check('#cmp-show');
    for (const c of await series()) for (const n of c.cols) if (n.startsWith('cmp_') && n !== 'cmp_tau_bar') assert.ok(c.shown.includes(n), `${n} shown`);

    // Swap: the unquantized ship becomes the main one.
    await page.click('#cmp-swap');
    await page.waitForFunction(() => {
      const q = new URL(location.href).searchParams;
      return q.get('chi_psi') === '0' && q.has('compare') && JSON.parse(q.get('compare')).chi_psi === 0.002;
    });
    assert.equal(await page.inputValue('#param-chi'), '0');
    // Remove it: the series and the table go.
    await page.click('#cmp-remove');
    await page.waitForSelector('#cmp-table', { state: 'hidden' });
    for (const c of await series()) assert.ok(!c.cols.some((n) => n.startsWith('cmp_')));
    assert.ok(await page.isHidden('#cmp-table'));
    await page.screenshot({ path: path.join(artifacts, 'dashboard-comparison.png'), fullPage: true });
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('the link: a loss set in its panel reaches the run, the panel counts it, and the comparison is against an ideal link', async () => {
    const { page, errors } = await openPage(`${base}/`, { width: 1280, height: 1400 });
    const id = await sessionId(page);
    assert.ok(await page.isHidden('#link-table'));
    assert.match(await page.textContent('#link-status'), /ideal/);
    await page.click('#group-link-box summary');
    await page.fill('#param-loss_tau', '0.2');
    await page.press('#param-loss_tau', 'Enter');
    await linkSays(page, 'loss_tau', 0.2);
    const detail = await getSession(id);
    assert.equal(detail.params.loss_tau, 0.2);
    assert.ok(!('loss_psi' in detail.params), 'the other channels keep an ideal link (a key beyond the paper at its default is left out)');
    // The panel shows the stream's counts: Q(tau) loses about a fifth of its messages, the others none.
    await page.waitForFunction(() => {
      const row = document.querySelector('#link-rows tr[data-channel="q_tau"]');
      return row && Number(row.children[2].textContent) > 50;
    }, null, { timeout: 10000 });
    const rows = await page.evaluate(() => Object.fromEntries([...document.querySelectorAll('#link-rows tr')].map((tr) =>
      [tr.dataset.channel, [...tr.querySelectorAll('td')].map((td) => Number(td.textContent))])));
    const [sent, lost] = rows.q_tau;
    assert.ok(lost / sent > 0.1 && lost / sent < 0.3, `Q(tau): ${lost} of ${sent} lost`);
    assert.equal(rows.q_psi[1], 0, 'Q(psi) loses nothing');
    const server = (await getSession(id)).metrics.link.q_tau;
    assert.ok(server.sent >= sent && server.lost >= lost, 'the panel shows the server\'s counts, a moment old');
    // Each receiver's value is plotted over its sender's: the stream carries
    // rx_* while the link is on, and Q(tau) held lags Q(tau) sent where
    // messages were lost (a fifth of them) while Q(psi) held is Q(psi).
    for (const plot of ['plot-link-psi', 'plot-link-tau']) {
      await page.waitForFunction((i) => Number(document.getElementById(i).dataset.points) > 50, plot);
    }
    assert.equal(await page.getAttribute('#plot-link-tau', 'data-series'), 'q_tau rx_tau');
    const smp = await samples(page);
    const on = smp.t.map((_, i) => i).filter((i) => !Number.isNaN(smp.rx_tau[i]));
    assert.ok(on.length > 100, `${on.length} samples with the receivers' columns`);
    const differ = on.filter((i) => smp.rx_tau[i] !== smp.q_tau[i]).length;
    assert.ok(differ > 0 && differ < on.length, `Q(tau) held differs from Q(tau) sent at ${differ} of ${on.length} samples`);
    assert.ok(on.every((i) => smp.rx_psi[i] === smp.q_psi[i]), 'over its ideal link Q(psi) arrives at once');
    assert.ok(Number.isNaN(smp.rx_tau[0]), 'before the link was on, no receivers\' columns');
    // An out-of-range loss is refused with the server's reason and changes nothing.
    await page.fill('#param-loss_tau', '1.5');
    await page.press('#param-loss_tau', 'Enter');
    await page.waitForFunction(() => /loss_tau = 1.5 is outside its range/.test(document.getElementById('error-loss_tau').textContent));
    assert.equal((await getSession(id)).params.loss_tau, 0.2);
    // Against an ideal link: the comparison overrides every link key to 0.
    await page.click('#cmp-ideal-link');
    await page.waitForSelector('#cmp-table:not([hidden])');
    assert.deepEqual((await getSession(id)).comparison.overrides, { budget: 0, delay: 0, jitter: 0, loss: 0 });
    // The comparison table gains the link's rows: the main ship loses messages, the ideal one none.
    await page.waitForSelector('#cmp-rows tr[data-metric="link.q_tau.lost"]');
    const lostRow = await page.evaluate(() => [...document.querySelectorAll('#cmp-rows tr[data-metric="link.q_tau.lost"] td')].map((td) => td.textContent));
    assert.ok(Number(lostRow[0]) > 0, `main ship: ${lostRow[0]} lost`);
    assert.equal(lostRow[1], '0', 'over the ideal link nothing is lost');
    await page.screenshot({ path: path.join(artifacts, 'dashboard-link.png'), fullPage: true });
    assert.deepEqual(errors.filter((e) => !/400/.test(e)), []);  // the refused value logs its answer
    await page.close();
  });

  it('a follower sees the comparison read-only', async () => {
    const { page: owner } = await openPage(`${base}/`);
    await owner.click('#cmp-half');
    await owner.waitForSelector('#cmp-table:not([hidden])');
    const id = await sessionId(owner);
    const { page, errors } = await openPage(`${base}/?session=${id}`);
    await page.waitForFunction(() => JSON.parse(document.getElementById('ship').dataset.scene || '{}').ghost, null, { timeout: 5000 });
    assert.match(await page.textContent('#cmp-status'), /where chi_psi = 0\.001, chi_r = 0\.001, chi_tau = 0\.001\./);
    for (const sel of ['#cmp-unquantized', '#cmp-half', '#cmp-swap', '#cmp-remove', '#cmp-epsilon-value']) {
      assert.ok(await page.isDisabled(sel), `${sel} is disabled`);
    }
    assert.ok(await page.isVisible('#cmp-table'));
    assert.ok((await plotsSay(page))[0].cols.includes('cmp_psi'));
    assert.deepEqual(errors, []);
    await page.close();
    await owner.close();
  });

  it('reproduces scenario 1: the figures are drawn and the table is the API\'s numbers', async () => {
    const { page, errors } = await openPage(`${base}/`, { width: 1280, height: 1400 });
    await page.click('#paper-1');
    await page.waitForFunction(() => /done/.test(document.getElementById('paper-status').textContent), null, { timeout: 20000 });
    assert.ok(await page.isVisible('#paper-figures'));
    const points = await page.evaluate(() => Object.fromEntries(['heading', 'error', 'eso', 'rudder'].map((k) =>
      [k, Number(document.getElementById(`paper-plot-${k}`).dataset.points)])));
    assert.equal(Object.keys(points).length, 4);
    for (const [name, n] of Object.entries(points)) assert.ok(n > 1000, `figure ${name} is drawn (${n} points)`);
    const table = await page.evaluate(() => [...document.querySelectorAll('#paper-rows tr')].map((tr) => ({
      id: tr.dataset.case, cells: [...tr.querySelectorAll('td')].map((td) => td.textContent) })));
    assert.deepEqual(table.map((r) => r.id), ['a', 'b', 'c', 'd']);
    const schema = await (await fetch(`${base}/api/schema`)).json();
    const steps = { a: [0, 0, 0], b: [0.002, 0.002, 0.002], c: [0, 0, 0.002], d: [0.002, 0.002, 0] };
    for (const row of table) {
      const [chi_psi, chi_r, chi_tau] = steps[row.id];
      const r = await fetch(`${base}/api/runs`, { method: 'POST', body: JSON.stringify({ ...schema.paper, scenario: 'paper-1', chi_psi, chi_r, chi_tau, points: 2, columns: ['psi'] }) });
      const { summary } = await r.json();
      const num = (t) => Number(t.replaceAll(',', ''));
      assert.equal(num(row.cells[0]), summary.executions_tau, `${row.id}: executions of tau`);
      assert.equal(num(row.cells[1]), summary.executions_q_tau, `${row.id}: executions of Q(tau)`);
      assert.equal(num(row.cells[2]), summary.messages_q_tau, `${row.id}: Q(tau) changes`);
      assert.ok(Math.abs(num(row.cells[3]) - summary.rms_heading_error) <= 5e-4 * summary.rms_heading_error, `${row.id}: RMS error`);
    }
    // The batch run's summary is usv-sim's, exactly.
    const simBin = path.join(path.dirname(snapshotBin), 'usv-sim');
    const cli = JSON.parse(execFileSync(simBin, ['--scenario', 'paper-1', '--chi', '0.002', '--summary', '-']).toString());
    const viaApi = await (await fetch(`${base}/api/runs`, { method: 'POST', body: JSON.stringify({ ...schema.paper, scenario: 'paper-1', points: 2 }) })).json();
    assert.deepEqual(viaApi.summary, cli);
    assert.equal(table[0].cells[4], '11,854');  // the paper's printed counts, beside the measured ones
    assert.equal(table[1].cells[4], '1,463');
    // A figure's data downloads as CSV.
    const csv = await downloaded(page, '#paper-figures [data-csv="heading"]');
    assert.match(csv, /^t,psi,psi_d\n0,[-0-9.e]+,0\n/);  // min and max per bucket, from t = 0
    assert.equal(csv.trim().split('\n').length, 2001);      // 2000 points and the header
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('a small sweep draws its points; a click loads one into the live run, shift-click into the comparison', async () => {
    const { page, errors } = await openPage(`${base}/`, { width: 1280, height: 1400 });
    await page.fill('#sw-count', '8');
    await page.selectOption('#sw-x', 'executions_q_tau');
    await page.click('#sw-run');
    await page.waitForFunction(() => /8 of 8 runs done/.test(document.getElementById('sw-status').textContent), null, { timeout: 30000 });
    await page.waitForSelector('#sw-runs-box:not([hidden])');
    // The sweep's id, from its CSV link.
    const id = (await page.getAttribute('#sw-csv', 'href')).match(/\/api\/sweeps\/([0-9a-f]+)\?format=csv/)[1];
    await page.waitForFunction(() => document.querySelectorAll('#sw-runs-rows tr[data-x]').length >= 7);
    const runs = await page.evaluate(() => [...document.querySelectorAll('#sw-runs-rows tr')].map((tr) => ({
      n: Number(tr.dataset.run), drawn: 'x' in tr.dataset, x: Number(tr.dataset.x), y: Number(tr.dataset.y) })));
    assert.equal(runs.length, 8);
    assert.ok(runs.filter((r) => r.drawn).length >= 7, 'the runs are on the plot');
    const api = await (await fetch(`${base}/api/sweeps/${id}`)).json();
    assert.equal(api.status, 'done');
    assert.equal(api.rows.length, 8);
    const csv = await (await fetch(`${base}${await page.getAttribute('#sw-csv', 'href')}`)).text();
    assert.equal(csv.trim().split('\n').length, 9, 'the CSV link answers the 8 runs and a header');
    // Where a run is drawn, in page pixels (the table says where in the plot area), and its chi from the API.
    const chiOf = (k) => api.rows[k][api.columns.indexOf('chi')];
    const at = async (k) => {
      const r = await page.locator('#sw-scatter .u-over').boundingBox(), run = runs.find((x) => x.n === k);
      assert.ok(run.drawn, `run ${k} is drawn`);
      return { x: r.x + run.x, y: r.y + run.y, chi: chiOf(k) };
    };
    const target = await at(5);
    await page.mouse.move(target.x, target.y);
    await page.mouse.click(target.x, target.y);
    await linkSays(page, 'chi', target.chi);
    assert.equal((await getSession(await sessionId(page))).params.chi, target.chi);
    const other = await at(2);
    await page.mouse.move(other.x, other.y);
    await page.keyboard.down('Shift');
    await page.mouse.click(other.x, other.y);
    await page.keyboard.up('Shift');
    await page.waitForFunction((chi) => {
      const q = new URL(location.href).searchParams;
      return q.has('compare') && JSON.parse(q.get('compare')).chi === chi;
    }, other.chi, { timeout: 5000 });
    assert.equal(linked(page).chi, String(target.chi), 'the live run keeps its setting');
    // The table's own button loads a run too (without a pointer).
    await page.click('#sw-runs-box summary');
    await page.click('#sw-runs-rows tr[data-run="7"] button:text("Load")');
    await linkSays(page, 'chi', chiOf(7));
    await page.screenshot({ path: path.join(artifacts, 'dashboard-tradeoff.png'), fullPage: true });
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('a cancelled sweep stops', async () => {
    const { page, errors } = await openPage(`${base}/`, { width: 1280, height: 1400 });
    await page.fill('#sw-count', '3000');
    await page.click('#sw-run');
    await page.waitForFunction(() => document.getElementById('sw-progress').value > 0, null, { timeout: 20000 });
    await page.click('#sw-cancel');
    await page.waitForFunction(() => /cancelled/.test(document.getElementById('sw-status').textContent), null, { timeout: 5000 });
    const id = (await page.getAttribute('#sw-csv', 'href')).match(/\/api\/sweeps\/([0-9a-f]+)/)[1];
    const first = await (await fetch(`${base}/api/sweeps/${id}`)).json();
    assert.equal(first.status, 'cancelled');
    assert.ok(first.done < 3000);
    await sleep(600);
    const later = await (await fetch(`${base}/api/sweeps/${id}`)).json();
    assert.equal(later.done, first.done, 'no run finishes after the cancel');
    assert.match(await page.textContent('#sw-status'), /cancelled/);
    assert.ok(!(await page.isDisabled('#sw-run')));
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('experiments: download one, open one, play a lesson with its notes; a follower sees the same note', async () => {
    const { page, errors } = await openPage(`${base}/`, { width: 1280, height: 1400 });
    await page.fill('#param-c1', '2.5');
    await page.press('#param-c1', 'Enter');
    await linkSays(page, 'c1', 2.5);
    const x = JSON.parse(await downloaded(page, '#btn-download-experiment'));
    assert.equal(x.version, 1);
    assert.ok(x.events.some((e) => e.params && e.params.c1 === 2.5), 'the change is on the timeline');
    assert.ok(x.end_k > 0);

    // A bad file is refused, naming the event, and the page keeps its run.
    const id0 = await sessionId(page);
    const dir = mkdtempSync(path.join(os.tmpdir(), 'usv-exp-'));
    const bad = path.join(dir, 'bad.json');
    writeFileSync(bad, JSON.stringify({ version: 1, events: [{ k: 10, params: { c1: 2 } }, { k: 5, params: { c1: 3 } }] }));
    await page.setInputFiles('#open-experiment', bad);
    await page.waitForFunction(() => /refused/.test(document.getElementById('experiment-status').textContent));
    assert.match(await page.textContent('#experiment-status'), /events\[1\]/);
    assert.equal(await sessionId(page), id0);

    // A good one replays: its note shows, it pauses where the note says, Continue resumes.
    const good = path.join(dir, 'good.json');
    writeFileSync(good, JSON.stringify({ version: 1, title: 'two notes', params: { chi: 0.01 }, time_scale: 5,
      events: [{ k: 0, note: { title: 'First', text: 'watch' } }, { k: 1500, note: { title: 'Stop', text: 'look', pause: true } }] }));
    await page.setInputFiles('#open-experiment', good);
    await page.waitForFunction((old) => document.querySelector('[data-testid=session-id]').textContent !== old &&
      new URL(location.href).searchParams.get('chi') === '0.01', id0);
    await page.waitForFunction(() => document.getElementById('note-title').textContent === 'Stop' && document.getElementById('status').textContent === 'paused',
      null, { timeout: 10000 });
    assert.ok(await page.isVisible('#note-continue'));
    const id1 = await sessionId(page);
    // The follower sees the same note at the same moment.
    const { page: follower } = await openPage(`${base}/?session=${id1}`);
    await follower.waitForFunction(() => document.getElementById('note-title').textContent === 'Stop');
    assert.ok(await follower.isHidden('#note-continue'), 'followers cannot resume');
    await page.click('#note-continue');
    await page.waitForFunction(() => document.getElementById('status').textContent === 'running');
    assert.equal((await getSession(id0)).error !== undefined, true, 'the page\'s old session was ended');

    // The lessons are listed, and one plays.
    const lessons = await page.evaluate(() => [...document.querySelectorAll('#lesson option')].map((o) => o.value).filter(Boolean));
    assert.ok(lessons.length >= 3, `lessons listed: ${lessons}`);
    await page.selectOption('#lesson', '02-why-the-rudder-chatters');
    await page.click('#btn-lesson');
    await page.waitForFunction(() => document.getElementById('note-title').textContent === 'Watch Q(τ)', null, { timeout: 5000 });
    assert.ok(await page.isVisible('#note-panel'));
    rmSync(dir, { recursive: true, force: true });
    assert.deepEqual(errors.filter((e) => !/400|404/.test(e)), []);  // the refused file and the ended session log their answers
    await follower.close();
    await page.close();
  });

  it('a note typed into the live run shows on the owner\'s and a follower\'s screen as text, and the experiment keeps it', async () => {
    const { page } = await openPage(`${base}/`);
    const id = await sessionId(page);
    const { page: follower } = await openPage(`${base}/?session=${id}`);
    assert.ok(await follower.isDisabled('#btn-note'), 'a follower cannot add one');
    const hostile = '<img src=x onerror="window.__pwned=1"> Look at the rudder';
    await page.fill('#note-new-title', hostile);
    await page.fill('#note-new-text', 'It chatters at chi = 0.01.');
    await page.click('#btn-note');
    for (const p of [page, follower]) {
      await p.waitForFunction((t) => document.getElementById('note-title').textContent === t, hostile, { timeout: 5000 });
      assert.equal(await p.textContent('#note-text'), 'It chatters at chi = 0.01.');
      assert.equal(await p.evaluate(() => document.querySelectorAll('#note-panel img').length), 0, 'shown as text, not markup');
      assert.equal(await p.evaluate(() => window.__pwned), undefined);
    }
    const x = await (await fetch(`${base}/api/sessions/${id}/experiment`)).json();
    const notes = x.events.filter((e) => e.note);
    assert.equal(notes.length, 1);
    assert.equal(notes[0].note.title, hostile);
    // A pausing note pauses the run.
    await page.check('#note-new-pause');
    await page.fill('#note-new-title', 'Stop and look');
    await page.click('#btn-note');
    await page.waitForFunction(() => document.getElementById('status').textContent === 'paused', null, { timeout: 5000 });
    await page.close();
    await follower.close();
  });

  it('the page comes with its security headers, and the policy is really enforced', async () => {
    const page = await browser.newPage();
    openPages.add(page);
    page.on('close', () => openPages.delete(page));
    const res = await page.goto(`${base}/`);
    const h = res.headers();
    assert.match(h['content-security-policy'], /script-src 'self'/);
    assert.doesNotMatch(h['content-security-policy'], /unsafe-inline|unsafe-eval/);
    assert.equal(h['x-content-type-options'], 'nosniff');
    assert.equal(h['referrer-policy'], 'no-referrer');
    // An inline script added to the page is refused and logged: the check in
    // afterEach sees what a violation looks like.
    const seen = [];
    page.on('console', (m) => { if (/Content Security Policy/i.test(m.text())) seen.push(m.text()); });
    await page.setContent('<script>window.__ran = 1</script>').catch(() => {});
    await page.goto(`${base}/`);
    await page.evaluate(() => { const s = document.createElement('script'); s.textContent = 'window.__ran = 1'; document.body.append(s); });
    await sleep(200);
    assert.equal(await page.evaluate(() => window.__ran), undefined);
    assert.ok(seen.length >= 1, 'the refused inline script was reported');
    cspViolations.length = 0;  // this test's own, on purpose
    await page.close();
  });

  it('axe-core finds no WCAG 2.1 A/AA violation: every panel open, the follower view, a phone', async () => {
    const audit = async (page, label) => {
      await page.evaluate(() => {  // every panel open, a comparison showing its table
        for (const d of document.querySelectorAll('details')) d.open = true;
      });
      if (await page.isEnabled('#cmp-unquantized').catch(() => false)) {
        await page.click('#cmp-unquantized');
        await page.waitForSelector('#cmp-table:not([hidden])');
      }
      await sleep(600);  // plots drawn, legends filled
      await axeAudit(page, label);
    };
    const { page } = await openPage(`${base}/`, { width: 1280, height: 2600 });
    await audit(page, 'every panel');
    const id = await sessionId(page);
    const { page: follower } = await openPage(`${base}/?session=${id}`, { width: 1280, height: 2600 });
    await audit(follower, 'follower');
    const { page: phone } = await openPage(`${base}/`, { width: 390, height: 844 });
    await audit(phone, 'phone');
    for (const p of [page, follower, phone]) await p.close();
  });

  it('reconnects by itself after a restart without a journal, says so meanwhile, and that the session is new', async () => {
    const { page } = await openPage(`${base}/`);
    const oldId = await sessionId(page);
    await stopServer(server);
    await page.waitForFunction(() => !document.getElementById('banner').hidden &&
      /reconnecting/.test(document.getElementById('banner').textContent), null, { timeout: 5000 });
    ({ child: server } = await startServer(port));
    await page.waitForFunction((old) => {
      const id = document.querySelector('[data-testid=session-id]').textContent;
      return id && id !== old;
    }, oldId, { timeout: 10000 });
    // A server without its journal did not keep the session: the page says so plainly.
    await page.waitForFunction(() => /did not keep the session/.test(document.getElementById('banner').textContent), null,
                               { timeout: 5000 });
    const t1 = await simTime(page);
    await sleep(800);
    assert.ok((await simTime(page)) > t1);
    await page.close();
  });

  it('carries on in the same session, owner and follower, after a kill -9 and a restart on its state directory', async () => {
    const stateDir = mkdtempSync(path.join(os.tmpdir(), 'usv-state-'));
    await stopServer(server);
    ({ child: server } = await startServer(port, stateDir));
    const { page } = await openPage(`${base}/`);
    const id = await sessionId(page);
    const { page: follower } = await openPage(`${base}/?session=${id}`);
    await sleep(1800);  // the journal keeps each session's position every half second
    const tBefore = await simTime(page);
    await new Promise((resolve) => { server.once('exit', resolve); server.kill('SIGKILL'); });  // our own child
    for (const p of [page, follower]) {
      await p.waitForFunction(() => !document.getElementById('banner').hidden &&
        /reconnecting/.test(document.getElementById('banner').textContent), null, { timeout: 5000 });
    }
    ({ child: server } = await startServer(port, stateDir));
    for (const p of [page, follower]) {
      await p.waitForFunction(() => document.getElementById('banner').hidden, null, { timeout: 8000 });
      assert.equal(await sessionId(p), id);  // the same session, not a new one
    }
    await sleep(1000);
    assert.ok((await simTime(page)) > tBefore);
    // The plots' samples run on without a gap or a repeat across the outage:
    // the stream's density (about 250 a second, steps of 4-5 ms) throughout,
    // the backlog since the reconnect included (a lost stretch would be the
    // outage, half a second or more).
    for (const p of [page, follower]) {
      const all = (await samples(p)).t;
      // From a second before the kill on (a page's first event brings the
      // history before it opened, thinned: that is not the outage).
      const t = all.filter((v) => v >= tBefore - 1);
      assert.ok(all[0] < tBefore - 1 && t.length > 100 && t[t.length - 1] > tBefore + 0.5, 'the samples span the outage');
      const steps = t.slice(1).map((v, i) => v - t[i]);
      assert.ok(steps.every((d) => d > 0), 'time only goes forward');
      const worst = steps.indexOf(Math.max(...steps));
      assert.ok(steps[worst] < 0.02, `no gap: the largest step is ${steps[worst]} s, after t = ${t[worst]} (the kill near ${tBefore})`);
    }
    await page.close();
    await follower.close();
    await stopServer(server);
    ({ child: server } = await startServer(port));
    rmSync(stateDir, { recursive: true, force: true });
  });
});

describe('a class', () => {
  afterEach(async () => {
    for (const p of [...openPages]) await p.close();
    const violations = cspViolations.splice(0);
    assert.deepEqual(violations, [], 'Content-Security-Policy violations');
  });

  // A student's page: the join link (or the dashboard with the code typed),
  // a name, then the student's own run.
  async function student(url, name, typeCode) {
    const page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
    openPages.add(page);
    page.on('close', () => openPages.delete(page));
    page.on('console', (m) => { if (/Content Security Policy/i.test(m.text())) cspViolations.push(m.text()); });
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(url);
    if (typeCode) {
      await page.waitForFunction(() => document.querySelector('[data-testid=session-id]').textContent);
      await page.fill('#join-other-code', typeCode);
      await Promise.all([page.waitForURL(/\?join=/), page.click('#join-other button[type=submit]')]);
    }
    await page.waitForSelector('#join-dialog:not([hidden])');
    await page.fill('#join-name', name);
    await page.click('#btn-join');
    await page.waitForFunction(() => document.querySelector('[data-testid=session-id]').textContent &&
      document.getElementById('sim-time').textContent !== '' && !document.getElementById('class-line').hidden);
    return { page, errors };
  }
  const tileOf = (teacher, name) => teacher.evaluateHandle((n) => [...document.querySelectorAll('#tiles .tile')]
    .find((t) => t.querySelector('h3').textContent === n), name);

  it('a teacher and two students: joining by code, a live note, a pushed setting, the spotlight, a met challenge, the exports', async () => {
    // The teacher's dashboard: a short settle_time, so that a challenge on
    // the error can be met within seconds; then a class from this setup.
    const { page: dash, errors } = await openPage(`${base}/`);
    await dash.click('#group-advanced-box summary');
    await dash.fill('#param-settle_time', '0.5');
    await dash.press('#param-settle_time', 'Enter');
    await linkSays(dash, 'settle_time', '0.5');
    await dash.fill('#class-new-title', 'Period 3');
    const [teacher] = await Promise.all([dash.context().waitForEvent('page'), dash.click('#btn-class')]);
    openPages.add(teacher);
    teacher.on('close', () => openPages.delete(teacher));
    teacher.on('console', (m) => { if (/Content Security Policy/i.test(m.text())) cspViolations.push(m.text()); });
    teacher.on('pageerror', (e) => errors.push(String(e)));
    await teacher.waitForFunction(() => document.getElementById('join-code').textContent.length === 6);
    const code = await teacher.textContent('#join-code');
    assert.equal(await teacher.textContent('[data-testid=class-title]'), 'Period 3');
    // The QR code is of the join link, drawn from its modules.
    const qr = await teacher.evaluate(() => ({ text: document.getElementById('join-qr').dataset.text, modules: Number(document.getElementById('join-qr').dataset.modules) }));
    assert.equal(qr.text, `${base}/?join=${code}`);
    assert.ok(qr.modules >= 21, `a QR code has at least 21 modules a side, not ${qr.modules}`);

    // Two students: one by the link with a hostile name, one typing the code on the dashboard.
    const hostile = '<img src=x onerror="window.__pwned=1">A';  // 39 bytes: a name is at most 40
    const { page: a, errors: errorsA } = await student(`${base}/?join=${code}`, hostile);
    const { page: b, errors: errorsB } = await student(`${base}/`, 'Bo', code.toLowerCase());
    const idA = await sessionId(a), idB = await sessionId(b);
    assert.notEqual(idA, idB, 'a session each');
    assert.match(await a.textContent('#class-line'), /Class “Period 3”: you are <img src=x/);
    for (const s of [idA, idB]) assert.equal((await getSession(s)).params.settle_time, 0.5, 'from the class\'s setup');
    await teacher.waitForFunction(() => document.querySelectorAll('#tiles .tile').length === 2);
    assert.ok(await tileOf(teacher, hostile), 'the name shown as text');
    for (const p of [teacher, a]) {
      assert.equal(await p.evaluate(() => document.querySelectorAll('#tiles img, #class-line img, #board img').length), 0);
      assert.equal(await p.evaluate(() => window.__pwned), undefined);
    }

    // A note on every screen at once.
    await teacher.fill('#cls-note-title', 'Watch the rudder');
    await teacher.fill('#cls-note-text', 'It chatters.');
    await teacher.click('#cls-note');
    for (const p of [a, b]) await p.waitForFunction(() => document.getElementById('note-title').textContent === 'Watch the rudder', null, { timeout: 5000 });
    for (const s of [idA, idB]) {
      const x = await (await fetch(`${base}/api/sessions/${s}/experiment`)).json();
      assert.ok(x.events.some((e) => e.note && e.note.title === 'Watch the rudder'), 'recorded in every student\'s experiment');
    }

    // A setting pushed to everyone reaches every student's controls.
    await teacher.selectOption('#cls-push-key', 'chi');
    await teacher.fill('#cls-push-value', '0.02');
    await teacher.click('#cls-push');
    for (const p of [a, b]) await p.waitForFunction(() => document.getElementById('param-chi').value === '0.02', null, { timeout: 5000 });
    await teacher.waitForFunction(() => [...document.querySelectorAll('#tiles .v-value')].every((d) => d.textContent === '0.02'));

    // Ada tries her own chi (a free class); the teacher spotlights her run: Bo's comparison is her setting.
    await a.fill('#param-chi', '0.05');
    await a.press('#param-chi', 'Enter');
    await teacher.waitForFunction((n) => [...document.querySelectorAll('#tiles .tile')].some((t) => t.querySelector('h3').textContent === n && t.querySelector('.v-value').textContent === '0.05'), hostile);
    await (await tileOf(teacher, hostile)).evaluate((t) => t.querySelector('.v-spot').click());
    await b.waitForSelector('#cmp-table:not([hidden])', { timeout: 5000 });
    assert.equal((await getSession(idB)).comparison.params.chi, 0.05, 'Bo\'s comparison ship is Ada\'s setting');
    assert.equal((await getSession(idB)).params.chi, 0.02, 'Bo\'s own run unchanged');
    assert.equal((await getSession(idA)).comparison, null, 'the spotlit run itself has none');

    // A challenge both runs meet: each tile says so, the leaderboard ranks them, the student's line says so.
    await teacher.selectOption('#cls-ch-metric1', 'rms_heading_error');
    await teacher.fill('#cls-ch-value1', '10');
    await teacher.selectOption('#cls-ch-metric2', 'bits_per_s_fixed');
    await teacher.fill('#cls-ch-value2', '1000000');
    await teacher.click('#cls-ch-set');
    await teacher.waitForFunction(() => [...document.querySelectorAll('#tiles .tile')].every((t) => t.dataset.met === 'true'), null, { timeout: 10000 });
    await teacher.waitForFunction(() => document.querySelectorAll('#board li').length === 2);
    assert.match(await teacher.textContent('#board li:first-child'), /chi = 0\.05/, 'the largest chi first');
    await teacher.check('#board-anon');
    await teacher.waitForFunction(() => !document.getElementById('board').textContent.includes('Bo'));
    await a.waitForFunction(() => document.getElementById('class-line').dataset.met === 'true', null, { timeout: 5000 });
    // A goal nobody meets: not met.
    await teacher.selectOption('#cls-ch-metric2', '');
    await teacher.fill('#cls-ch-value1', '0.0000001');
    await teacher.click('#cls-ch-set');
    await teacher.waitForFunction(() => [...document.querySelectorAll('#tiles .tile')].every((t) => t.dataset.met === 'false'));

    // A click on a tile opens that student's run read-only.
    const [opened] = await Promise.all([teacher.context().waitForEvent('page'),
      (await tileOf(teacher, 'Bo')).evaluate((t) => t.querySelector('h3').click())]);
    openPages.add(opened);
    opened.on('close', () => openPages.delete(opened));
    await opened.waitForFunction(() => document.querySelector('[data-testid=session-id]').textContent);
    assert.equal(await opened.textContent('[data-testid=session-id]'), idB);
    assert.ok(await opened.isDisabled('#btn-pause'), 'read-only');
    await opened.close();

    // The class on the map: a point a student.
    await teacher.waitForFunction(() => document.getElementById('class-map').dataset.points === '2');

    // The exports: a row a student, and every experiment in one zip.
    const csv = (await downloaded(teacher, '#cls-csv')).trim().split('\n');
    assert.equal(csv.length, 3);
    assert.match(csv[0], /^student,name,present,status,t,chi,/);
    assert.ok(csv.some((l) => l.startsWith('s2,Bo,true,')), csv.join('\n'));
    const [dl] = await Promise.all([teacher.waitForEvent('download'), teacher.click('#cls-zip')]);
    const zip = Buffer.concat(await (await dl.createReadStream()).toArray());
    assert.equal(zip.subarray(0, 2).toString(), 'PK', 'a zip archive');
    assert.ok(zip.includes('students.json') && zip.includes('s1-img-src-x-onerror-') && zip.includes('s2-Bo.json'), 'a file a student, named by the id and the name\'s letters');
    // The teacher's page and a student's meet WCAG 2.1 A/AA as the dashboard does.
    await axeAudit(teacher, 'the class page');
    await axeAudit(b, 'a student\'s page');

    // Ending the class (the page asks first) ends its runs: a student's page says so.
    teacher.once('dialog', (d) => d.accept());
    await teacher.click('#cls-end');
    await teacher.waitForFunction(() => /has ended/.test(document.getElementById('banner').textContent));
    assert.equal((await fetch(`${base}/api/sessions/${idA}`)).status, 404);
    await a.waitForFunction(() => /The class has ended/.test(document.getElementById('banner').textContent), null, { timeout: 10000 });
    assert.deepEqual([...errors, ...errorsA, ...errorsB], []);
  });
});
