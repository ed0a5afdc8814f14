// The teacher's page of a class (class.html#<id>): the join code, its link
// and QR code; a tile a student (name, the studied setting, RMS and max
// heading error, bit/s, status, a heading dial), sortable and filterable;
// the class on the trade-off axes with a sweep behind it; the controls
// (pause, resume, reset, push a setting, a note, a challenge, the
// spotlight, the exports, the end). The class's token is the one its
// creation answered, kept in this browser's localStorage by the dashboard.
// Names are only ever set as text.
import { qrcode } from './node_modules/qrcode-generator/dist/qrcode.mjs';
import { color } from './colors.js';
import { downloadBlob } from './download.js';
import { challengeText, classTokenKey } from './classroom.js';
import { $, api, banner, refusal } from './store.js';

const POLL_MS = 500;  // the view is fetched twice a second
const id = location.hash.slice(1);
const token = localStorage.getItem(classTokenKey(id));
const view = { cls: null, schema: null, sweep: null, chart: null, tiles: new Map() };

// The class's API, with its token.
const call = (method, path, body) => api(method, path, body, token);

function say(r, done) {
  if (r.ok) { $('cls-status').textContent = done; if (r.json && r.json.students) show(r.json); return; }
  $('cls-status').textContent = `Refused: ${refusal(r)}`;
}

// ---- the header: code, link, QR ----
function showJoin(cls) {
  const url = `${location.origin}/?join=${cls.code}`;
  $('join-url').textContent = url;
  $('join-code').textContent = cls.code;
  const qr = qrcode(0, 'M');
  qr.addData(url);
  qr.make();
  const n = qr.getModuleCount(), canvas = $('join-qr'), g = canvas.getContext('2d');
  const cell = Math.floor(canvas.width / (n + 8)), off = Math.floor((canvas.width - cell * n) / 2);
  g.fillStyle = '#fff';
  g.fillRect(0, 0, canvas.width, canvas.height);
  g.fillStyle = '#000';
  for (let r = 0; r < n; r++) for (let c = 0; c < n; c++) if (qr.isDark(r, c)) g.fillRect(off + c * cell, off + r * cell, cell, cell);
  canvas.dataset.modules = String(n);
  canvas.dataset.text = url;
}

// ---- tiles ----
const fmt = (v, digits = 3) => (v == null || !Number.isFinite(v) ? '–' : Number(v.toPrecision(digits)).toString());

function dial(canvas, s) {
  const g = canvas.getContext('2d'), w = canvas.width, c = w / 2, r = w / 2 - 3;
  g.clearRect(0, 0, w, w);
  g.strokeStyle = color('muted');
  g.beginPath(); g.arc(c, c, r, 0, 2 * Math.PI); g.stroke();
  const ray = (deg, style, width) => {
    const a = (deg - 90) * Math.PI / 180;
    g.strokeStyle = style; g.lineWidth = width;
    g.beginPath(); g.moveTo(c, c); g.lineTo(c + r * Math.cos(a), c + r * Math.sin(a)); g.stroke();
    g.lineWidth = 1;
  };
  if (s.present) {
    ray(s.psi_d, color('muted'), 1);
    ray(s.psi, color('cyan'), 2);
  }
}

function tileFor(s) {
  let t = view.tiles.get(s.id);
  if (t) return t;
  const el = document.createElement('article');
  el.className = 'tile';
  el.dataset.student = s.id;
  el.innerHTML = '<canvas width="56" height="56" aria-hidden="true"></canvas><h3></h3><dl>'
    + '<dt class="k-study"></dt><dd class="v-value"></dd><dt>RMS error</dt><dd class="v-rms"></dd>'
    + '<dt>max |error|</dt><dd class="v-max"></dd><dt>bit/s</dt><dd class="v-bits"></dd><dt>status</dt><dd class="v-status"></dd></dl>'
    + '<p class="v-met"></p><div class="buttons"><a class="v-open" target="_blank" rel="noopener">Open</a>'
    + '<button type="button" class="v-spot">Spotlight</button></div>';
  el.querySelector('.v-spot').addEventListener('click', async () => {
    say(await call('PUT', `/api/classes/${id}/spotlight`, { student: s.id }), `${s.name}'s run is everyone's comparison now.`);
  });
  // A click anywhere on the tile opens the run read-only, as its "Open" link does (keyboards use the link).
  el.addEventListener('click', (e) => {
    if (!e.target.closest('a, button')) window.open(el.querySelector('.v-open').href, '_blank', 'noopener');
  });
  t = { el, canvas: el.querySelector('canvas') };
  view.tiles.set(s.id, t);
  return t;
}

function fillTile(t, s, cls) {
  const q = (sel) => t.el.querySelector(sel);
  q('h3').textContent = s.name;
  q('.k-study').textContent = cls.study;
  q('.v-open').href = `/?session=${encodeURIComponent(s.session)}`;
  q('.v-open').setAttribute('aria-label', `Open ${s.name}'s run read-only`);
  q('.v-value').textContent = s.present ? fmt(s.value, 4) : '–';
  q('.v-rms').textContent = s.present && s.settled ? `${fmt(s.rms_heading_error)}°` : '–';
  q('.v-max').textContent = s.present && s.settled ? `${fmt(s.max_abs_heading_error)}°` : '–';
  q('.v-bits').textContent = s.present ? fmt(s.bits_per_s_fixed, 4) : '–';
  q('.v-status').textContent = s.present ? s.status : 'left';
  q('.v-met').textContent = !cls.challenge ? '' : s.met ? 'challenge met' : 'not yet';
  t.el.classList.toggle('met', !!(cls.challenge && s.met));
  t.el.classList.toggle('spotlit', cls.spotlight === s.id);
  t.el.classList.toggle('gone', !s.present);
  t.el.dataset.met = String(!!s.met);
  dial(t.canvas, s);
}

const SORTS = {
  joined: () => 0,
  name: (a, b) => a.name.localeCompare(b.name),
  value: (a, b) => (b.value ?? -Infinity) - (a.value ?? -Infinity),
  rms: (a, b) => (a.rms_heading_error ?? Infinity) - (b.rms_heading_error ?? Infinity),
  bits: (a, b) => (a.bits_per_s_fixed ?? Infinity) - (b.bits_per_s_fixed ?? Infinity),
  met: (a, b) => Number(!!b.met) - Number(!!a.met),
};

function showTiles(cls) {
  const filter = $('tile-filter').value.trim().toLowerCase(), which = $('tile-show').value;
  const list = cls.students.filter((s) => (!filter || s.name.toLowerCase().includes(filter))
    && (which === 'all' || (which === 'met') === !!s.met));
  list.sort(SORTS[$('tile-sort').value] || SORTS.joined);
  const box = $('tiles');
  const order = list.map((s) => { const t = tileFor(s); fillTile(t, s, cls); return t.el; });
  // Moved only where the order changed, so a tile under the pointer stays put.
  order.forEach((el, i) => { if (box.children[i] !== el) box.insertBefore(el, box.children[i] || null); });
  while (box.children.length > order.length) box.lastChild.remove();
}

function showBoard(cls) {
  const anon = $('board-anon').checked;
  const met = cls.students.filter((s) => s.present && s.met).sort(SORTS.value);
  const board = $('board');
  board.replaceChildren(...met.map((s, i) => {
    const li = document.createElement('li');
    li.textContent = `${anon ? `Student ${String.fromCharCode(65 + (i % 26))}${i >= 26 ? Math.floor(i / 26) : ''}` : s.name}: ${cls.study} = ${fmt(s.value, 4)}, RMS ${fmt(s.rms_heading_error)}°, ${fmt(s.bits_per_s_fixed, 4)} bit/s`;
    return li;
  }));
  if (!cls.challenge) board.replaceChildren(Object.assign(document.createElement('li'), { textContent: 'Set a challenge first.' }));
}

// ---- the trade-off map ----
function drawMap(cls) {
  const el = $('class-map');
  const pts = cls.students.filter((s) => s.present && s.settled && s.bits_per_s_fixed > 0 && s.rms_heading_error > 0)
    .map((s) => [s.bits_per_s_fixed, s.rms_heading_error]);
  const sweep = (view.sweep || []).filter((p) => p[0] > 0 && p[1] > 0);
  const xs = [...new Set([...pts.map((p) => p[0]), ...sweep.map((p) => p[0])])].sort((a, b) => a - b);
  const at = (list) => { const m = new Map(list.map((p) => [p[0], p[1]])); return xs.map((x) => (m.has(x) ? m.get(x) : null)); };
  const data = [xs, at(sweep), at(pts)];
  el.dataset.points = String(pts.length);
  el.dataset.sweep = String(sweep.length);
  if (view.chart && view.chart.series.length === 3) { view.chart.setData(data); return; }
  const none = () => null;
  view.chart = new window.uPlot({
    width: Math.max(320, el.clientWidth), height: 300,
    scales: { x: { time: false, distr: 3 }, y: { distr: 3 } },
    axes: [{ stroke: color('muted'), grid: { stroke: color('grid') }, label: 'bit/s, all three channels (fixed code)' },
      { stroke: color('muted'), grid: { stroke: color('grid') }, size: 70, label: 'RMS heading error [°]', values: (u, t) => t.map((v) => (v == null ? '' : Number(v.toPrecision(3)))) }],
    series: [{ label: 'bit/s' },
      { label: `sweep of ${cls.study}`, stroke: color('muted'), width: 2, spanGaps: true, points: { show: true, size: 4 } },
      { label: 'students', stroke: color('cyan'), paths: none, points: { show: true, size: 9, fill: color('cyan') } }],
    cursor: { drag: { x: false, y: false } },
  }, data, el);
}

async function runSweep() {
  const cls = view.cls;
  if (!cls) return;
  const axis = { key: cls.study, start: Number($('map-from').value), stop: Number($('map-to').value), count: 12, spacing: 'log' };
  $('map-status').textContent = 'sweeping…';
  const r = await call('POST', '/api/sweeps', { ...cls.params, axes: [axis] });
  if (!r.ok) { $('map-status').textContent = `refused: ${refusal(r)}`; return; }
  const job = r.json.id;
  for (;;) {
    await new Promise((res) => setTimeout(res, 300));
    const s = await (await fetch(`/api/sweeps/${job}`)).json();
    $('map-status').textContent = `${s.done} of ${s.total} runs`;
    if (s.status === 'done' || s.status === 'cancelled') {
      const col = (n) => s.columns.indexOf(n);
      view.sweep = s.rows.filter((row) => row && !row[col('diverged')]).map((row) => [row[col('bits_per_s_fixed')], row[col('rms_heading_error')]]);
      $('map-status').textContent = `sweep of ${cls.study}: ${view.sweep.length} runs`;
      drawMap(cls);
      return;
    }
  }
}

// ---- one view of the class ----
function show(cls) {
  const first = !view.cls;
  view.cls = cls;
  if (first) {
    document.title = `USV Heading Lab · class ${cls.title}`;
    $('class-title').textContent = cls.title;
    $('class-mode').textContent = cls.mode === 'follow' ? 'students follow the teacher' : 'students change their own runs';
    $('class-study').textContent = cls.study;
    showJoin(cls);
    const spec = view.schema.params.find((p) => p.key === cls.study);
    if (spec) { $('map-from').value = String(Math.max(spec.min, spec.step || 0.001)); $('map-to').value = String(Math.min(spec.max, 0.1)); }
    $('cls-push-key').value = cls.study;
  }
  $('class-size').textContent = String(cls.students.length);
  $('cls-challenge').textContent = challengeText(cls.challenge) || 'No challenge.';
  $('cls-unspot').disabled = !cls.spotlight;
  showTiles(cls);
  showBoard(cls);
  drawMap(cls);
  document.body.dataset.updates = String(Number(document.body.dataset.updates || 0) + 1);
}

async function poll() {
  try {
    const r = await call('GET', `/api/classes/${id}`);
    if (r.ok) { banner(''); show(r.json); } else if (r.status === 404) { banner('This class has ended.'); return; } else banner(`The class's view: HTTP ${r.status}`);
  } catch {
    banner('Connection to the server lost: retrying…');
  }
  setTimeout(poll, POLL_MS);
}

function wire() {
  for (const p of view.schema.params.filter((row) => row.type === 'number')) $('cls-push-key').append(new Option(p.key, p.key));
  const metricOptions = [];
  for (const c of view.schema.metrics.columns.filter((col) => col.sweep && !['steps', 'diverged', 'reason'].includes(col.name))) {
    c.names.forEach((name, i) => {
      const label = c.per_channel ? c.label.replace('#', view.schema.metrics.channels[i].label) : c.label;
      metricOptions.push([name, `${label}${c.unit ? ` [${c.unit}]` : ''}`]);
    });
  }
  for (const [name, label] of metricOptions) {
    $('cls-ch-metric1').append(new Option(label, name));
    $('cls-ch-metric2').append(new Option(label, name));
  }
  $('cls-ch-metric1').value = 'rms_heading_error';
  for (const [btn, action] of [['cls-pause', 'pause'], ['cls-resume', 'resume'], ['cls-reset', 'reset']]) {
    $(btn).addEventListener('click', async () => say(await call('POST', `/api/classes/${id}/control`, { action }), `Everyone: ${action}.`));
  }
  $('cls-push-form').addEventListener('submit', async (e) => {
    e.preventDefault();
    const key = $('cls-push-key').value, value = Number($('cls-push-value').value);
    say(await call('PATCH', `/api/classes/${id}/params`, { [key]: value }), `Pushed ${key} = ${value} to everyone.`);
  });
  $('cls-note-form').addEventListener('submit', async (e) => {
    e.preventDefault();
    const title = $('cls-note-title').value.trim();
    if (!title) { $('cls-status').textContent = 'A note needs a title.'; return; }
    const r = await call('POST', `/api/classes/${id}/notes`, { title, text: $('cls-note-text').value, pause: $('cls-note-pause').checked });
    say(r, 'The note is on every screen.');
    if (r.ok) { $('cls-note-title').value = ''; $('cls-note-text').value = ''; }
  });
  $('cls-challenge-form').addEventListener('submit', async (e) => {
    e.preventDefault();
    const goals = [];
    for (const n of [1, 2]) {
      const metric = $(`cls-ch-metric${n}`).value, v = $(`cls-ch-value${n}`).value;
      if (metric && v !== '') goals.push({ metric, [$(`cls-ch-side${n}`).value]: Number(v) });
    }
    say(await call('PUT', `/api/classes/${id}/challenge`, { title: $('cls-ch-title').value, goals }), 'Challenge set.');
  });
  $('cls-ch-clear').addEventListener('click', async () => say(await call('DELETE', `/api/classes/${id}/challenge`), 'Challenge cleared.'));
  $('cls-unspot').addEventListener('click', async () => say(await call('DELETE', `/api/classes/${id}/spotlight`), 'Spotlight ended.'));
  const download = async (path, name) => {
    const r = await fetch(path, { headers: { Authorization: `Bearer ${token}` } });
    if (!r.ok) { $('cls-status').textContent = `Export refused: HTTP ${r.status}`; return; }
    downloadBlob(name, await r.blob());
  };
  $('cls-csv').addEventListener('click', () => download(`/api/classes/${id}/results.csv`, `usv-class-${id}-results.csv`));
  $('cls-zip').addEventListener('click', () => download(`/api/classes/${id}/experiments.zip`, `usv-class-${id}-experiments.zip`));
  $('cls-end').addEventListener('click', async () => {
    if (!window.confirm('End the class? Every student\'s run ends with it.')) return;
    const r = await call('DELETE', `/api/classes/${id}`);
    if (r.ok) { localStorage.removeItem(classTokenKey(id)); banner('The class has ended.'); } else say(r, '');
  });
  for (const el of ['tile-sort', 'tile-show', 'board-anon']) $(el).addEventListener('change', () => view.cls && show(view.cls));
  $('tile-filter').addEventListener('input', () => view.cls && show(view.cls));
  $('map-sweep').addEventListener('click', runSweep);
}

async function main() {
  if (!id || !token) {
    banner('This browser does not hold this class\'s token: open the class from the dashboard that started it.');
    return;
  }
  view.schema = await (await fetch('/api/schema')).json();
  wire();
  poll();
}

window.addEventListener('hashchange', () => location.reload());  // another class's page
main().catch((e) => banner(`Could not start: ${e.message}`));
