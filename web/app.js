// USV Heading Lab dashboard: one session per page (or a followed one,
// read-only), a Server-Sent Events stream, controls built from /api/schema.
import { drawShip } from './ship.js';
import { Plots, SampleBuffer } from './plots.js';
import { initBatchViews } from './batch.js';
import { downloadText as download } from './download.js';

const $ = (id) => document.getElementById(id);
const MAIN_KEYS = ['chi', 'c1', 'c2', 'varsigma', 'epsilon'];
const CHANNEL_KEYS = ['chi_psi', 'chi_r', 'chi_tau'];  // in a "per channel" disclosure under chi
const DISTURBANCE_KEYS = ['omega_bias', 'omega_amp', 'omega_period'];
const PRESETS = {
  'paper-1': { scenario: 'paper-1' },
  'paper-2': { scenario: 'paper-2' },
  coarse: { chi: 0.05 },
  unquantized: { chi: 0 },
  // The count claim's four cases (docs/MODEL.md, "The paper's count claim").
  'count-a': { chi: 0 },
  'count-b': { chi: 0.002 },
  'count-c': { chi_psi: 0, chi_r: 0, chi_tau: 0.002 },
  'count-d': { chi_psi: 0.002, chi_r: 0.002, chi_tau: 0 },
};
const KEEP_SECONDS = 60;
const TIME_SCALES = [0.1, 0.25, 0.5, 1, 2, 5, 10, 20, 50];  // offered where the schema's range allows

const state = {
  schema: null,      // rows of /api/schema by key
  order: [],
  id: null,
  token: null,
  follow: false,
  params: null,      // in force
  paramsVersion: 0,
  status: 'connecting',
  metrics: null,
  latest: null,      // newest sample (columns of one row)
  comparison: null,  // the comparison lane's state from the stream, or null
  cmpMetrics: null,
  cmpRows: [],       // the comparison table's rows, from the schema's metric table
  buffer: null,      // made from the schema's streamed columns
  ship: null,        // the picture and its settings, from the schema
  fixedScene: null,  // a scene shown instead of the live one (test hook)
  dirty: false,
  frozen: false,
  windowSeconds: 30,
  timeScale: 1,
  es: null,
  history: [],       // [wall ms, sim t, messages...] for per-second rates
  stats: { busyMs: 0, frames: 0, events: 0, since: performance.now() },
};
window.__usv = state;  // for the browser tests and the curious

// ---- HTTP ----
async function api(method, path, body) {
  const headers = { 'Content-Type': 'application/json' };
  if (state.token && method !== 'GET') headers.Authorization = `Bearer ${state.token}`;
  const res = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await res.text();
  let json = null;
  try { json = text ? JSON.parse(text) : null; } catch { json = null; }
  return { ok: res.ok, status: res.status, json };
}

function banner(text) {
  const b = $('banner');
  b.hidden = !text;
  b.textContent = text || '';
}

// ---- parameters, controls and the URL ----
const isLog = (row) => row.min >= 0 && row.max / Math.max(row.min, row.step) >= 1000;
const LOG_STEPS = 1000;
function toSlider(row, v) {
  if (!isLog(row)) return v;
  const lo = Math.max(row.min, row.step);
  if (v <= 0 || v < lo) return 0;
  return Math.round(LOG_STEPS * Math.log(v / lo) / Math.log(row.max / lo));
}
function fromSlider(row, pos) {
  if (!isLog(row)) return Number(pos);
  const lo = Math.max(row.min, row.step);
  if (Number(pos) === 0) return row.min;
  const v = lo * Math.pow(row.max / lo, Number(pos) / LOG_STEPS);
  return Number(v.toPrecision(3));
}

function buildControls() {
  for (const row of state.order) {
    if (row.key === 'scenario') {
      for (const c of row.choices) $('scenario').append(new Option(c, c));
      $('scenario').title = row.description;
      $('scenario').addEventListener('change', () => patch({ scenario: $('scenario').value }, 'scenario'));
      continue;
    }
    const group = MAIN_KEYS.includes(row.key) ? 'group-main' : CHANNEL_KEYS.includes(row.key) ? 'group-channels'
      : DISTURBANCE_KEYS.includes(row.key) ? 'group-disturbance' : 'group-advanced';
    const div = document.createElement('div');
    div.className = 'param';
    div.dataset.key = row.key;
    const unit = row.unit ? ` <small>[${row.unit}]</small>` : '';
    if (row.type === 'choice') {
      div.innerHTML = `<label for="param-${row.key}">${row.key}${unit}</label><select id="param-${row.key}"></select><span></span>`;
      const sel = div.querySelector('select');
      for (const c of row.choices) sel.append(new Option(c, c));
      sel.addEventListener('change', () => patch({ [row.key]: sel.value }, row.key));
    } else {
      div.innerHTML = `<label for="param-${row.key}">${row.key}${unit}</label>` +
        `<input type="range" id="slider-${row.key}" aria-label="${row.key} slider">` +
        `<input type="number" id="param-${row.key}" min="${row.min}" max="${row.max}" step="any">`;
      const slider = div.querySelector('input[type=range]'), num = div.querySelector('input[type=number]');
      if (isLog(row)) { slider.min = 0; slider.max = LOG_STEPS; slider.step = 1; } else { slider.min = row.min; slider.max = row.max; slider.step = row.step; }
      let timer = null;
      slider.addEventListener('input', () => {
        num.value = fromSlider(row, slider.value);
        clearTimeout(timer);
        timer = setTimeout(() => patch({ [row.key]: Number(num.value) }, row.key), 120);
      });
      num.addEventListener('change', () => {
        clearTimeout(timer);
        // An empty or unparsable field is sent as is: the server says what is wrong.
        const v = num.value.trim() === '' ? num.value : Number(num.value);
        patch({ [row.key]: v }, row.key);
      });
    }
    div.insertAdjacentHTML('beforeend', `<div class="help" id="help-${row.key}">${row.description}${row.apply === 'on-reset' ? ' (takes effect on reset)' : ''}</div>` +
      (CHANNEL_KEYS.includes(row.key) ? `<div class="link" id="link-${row.key}" role="status"></div>` : '') +
      `<div class="error" id="error-${row.key}" role="alert"></div>`);
    $(group).append(div);
    if (row.sets && !$('group-channels')) {
      // The keys this one sets get their own sliders, folded away under it.
      div.insertAdjacentHTML('afterend', '<details id="group-channels-box"><summary id="channels-toggle">per channel: Q(ψ), Q(r), Q(τ)</summary>' +
        '<div id="group-channels"></div></details>');
    }
  }
}

// Shows the values in force; a focused field is left alone (its owner is
// typing) unless it is `force`, the key whose change was just refused.
function showParams(force = null) {
  const p = state.params;
  if (!p) return;
  for (const row of state.order) {
    const v = p[row.key];
    if (row.key === 'scenario') { $('scenario').value = v; continue; }
    const el = $(`param-${row.key}`);
    if (!el || (document.activeElement === el && row.key !== force)) continue;
    el.value = v;
    const slider = $(`slider-${row.key}`);
    if (slider && document.activeElement !== slider) slider.value = toSlider(row, v);
  }
  // A channel follows chi until it is moved on its own.
  for (const key of CHANNEL_KEYS) {
    const el = $(`link-${key}`);
    if (!el || p[key] === undefined) continue;
    const linked = p[key] === p.chi;
    el.textContent = linked ? `follows chi (${p.chi})` : `own step, unlinked from chi (${p.chi})`;
    el.classList.toggle('unlinked', !linked);
  }
  // The comparison's epsilon to offer: twice the one in force, until edited.
  const eps = $('cmp-epsilon-value');
  if (eps && document.activeElement !== eps && !eps.dataset.edited) eps.value = Number((2 * p.epsilon).toPrecision(3));
  renderEquations();
  updateUrl();
}

function showPending(pending) {
  const keys = Object.keys(pending || {});
  $('pending').hidden = keys.length === 0;
  $('pending').textContent = keys.length ? `Waiting for reset: ${keys.map((k) => `${k} = ${pending[k]}`).join(', ')}` : '';
}

function clearErrors() {
  document.querySelectorAll('.param .error').forEach((e) => { e.textContent = ''; });
}

async function patch(change, key) {
  if (state.follow) return;
  clearErrors();
  const r = await api('PATCH', `/api/sessions/${state.id}/params`, change);
  if (r.ok) {
    state.params = r.json.params;
    state.sensitivity = r.json.sensitivity;
    state.paramsVersion = r.json.params_version;
    showPending(r.json.pending_on_reset);
    showParams();
    showComparison(r.json.comparison);
    return true;
  }
  const errors = (r.json && r.json.errors) || [{ key, error: (r.json && r.json.error) || `HTTP ${r.status}` }];
  for (const e of errors) {
    const where = $(`error-${e.key}`) || $(`error-${key}`);
    if (where) where.textContent = e.error;
  }
  showParams(key);  // back to the values in force
  return false;
}

function nonDefaultParams() {
  const out = {};
  if (!state.params) return out;
  for (const row of state.order) if (state.params[row.key] !== row.default) out[row.key] = state.params[row.key];
  return out;
}

function updateUrl() {
  if (state.follow) return;
  const q = new URLSearchParams(nonDefaultParams());
  if (state.comparison) q.set('compare', JSON.stringify(state.comparison.overrides));
  const url = `${location.pathname}${q.toString() ? `?${q}` : ''}`;
  history.replaceState(null, '', url);
  $('follow-link').textContent = `${location.origin}${location.pathname}?session=${state.id}`;
}

function paramsFromUrl() {
  const q = new URLSearchParams(location.search);
  const out = {};
  for (const [k, v] of q) {
    if (k === 'compare') {
      try { out.compare = JSON.parse(v); } catch { /* the server says what is wrong */ out.compare = v; }
      continue;
    }
    const row = state.schema[k];
    if (!row) continue;
    out[k] = row.type === 'choice' ? v : Number(v);
  }
  return out;
}

// ---- the loop's equations, with the gains in force ----
function renderEquations() {
  if (!window.katex || !state.params) return;
  const p = state.params;
  const n = (v) => String(Number(v.toPrecision(4)));
  const eqs = [
    String.raw`\dot\psi = r,\quad \dot r = a_1 r + a_2 r^3 + \omega(t) + b\,Q(\tau),\quad a_1 = -\tfrac{1}{T},\ a_2 = -\tfrac{a}{T},\ b = \tfrac{K}{T} = ${n(p.K / p.T)} \quad (1\text{–}2)`,
    String.raw`Q(s) = \chi \left\lfloor \tfrac{s}{\chi} + \tfrac12 \right\rfloor,\quad \chi = ${n(p.chi)} \quad (3)`,
    String.raw`\breve\eta_1 = Q(\psi) - \psi_d,\qquad \breve{\bar x}_2 = -c_1\breve\eta_1 + \dot\psi_d,\quad c_1 = ${n(p.c1)} \quad (13,15)`,
    String.raw`\varsigma\,\dot{\breve\alpha} + \breve\alpha = \breve{\bar x}_2,\quad \varsigma = ${n(p.varsigma)}\,\text{s},\qquad \breve\eta_2 = Q(r) - \breve\alpha \quad (16,14)`,
    String.raw`\dot z_1 = z_2 + \tfrac{3}{\varepsilon}(Q(\psi) - z_1),\ \dot z_2 = z_3 + b\tau + \tfrac{3}{\varepsilon^2}(Q(\psi) - z_1),\ \dot z_3 = \tfrac{1}{\varepsilon^3}(Q(\psi) - z_1),\quad \varepsilon = ${n(p.epsilon)} \quad (17)`,
    String.raw`\tau = \frac{-\hat\sigma + \dot{\breve\alpha} - c_2\breve\eta_2}{b},\quad \hat\sigma = z_3,\quad c_2 = ${n(p.c2)} \quad (18)`,
  ];
  $('equations').innerHTML = '';
  for (const e of eqs) {
    const div = document.createElement('div');
    window.katex.render(e, div, { displayMode: true, throwOnError: false });
    $('equations').append(div);
  }
}

// ---- the stream ----
function onEvent(msg) {
  const t0 = performance.now();
  const ev = JSON.parse(msg.data);
  state.stats.events++;
  const s = ev.samples;
  if (s && s.t.length) {
    const n = s.t.length;
    if (s.t[n - 1] < state.buffer.lastT()) state.buffer.clear();  // the run was reset: time went back
    // A new stream starts with history we may hold already: keep only what is newer.
    let first = 0;
    while (first < n && s.t[first] <= state.buffer.lastT()) first++;
    if (first < n) {
      const fresh = first === 0 ? s : Object.fromEntries(Object.keys(s).map((c) => [c, s[c].slice(first)]));
      state.buffer.lemma2Bound = ev.metrics.lemma2_bound;
      state.buffer.append(fresh, KEEP_SECONDS);
      state.latest = Object.fromEntries(Object.keys(s).map((c) => [c, s[c][n - 1]]));
      state.dirty = true;
    }
  }
  state.metrics = ev.metrics;
  showComparison(ev.comparison);
  showNote(ev.note, ev.status);
  state.status = ev.status;
  $('status').textContent = ev.status === 'diverged' ? `diverged: ${ev.reason}` : ev.status;
  if (ev.status === 'diverged') banner(`The run diverged: ${ev.reason} Reset to start again.`);
  else if ($('banner').textContent.startsWith('The run diverged')) banner('');
  $('btn-pause').textContent = ev.status === 'paused' ? 'Resume' : 'Pause';
  if (ev.params_version !== state.paramsVersion) refreshSession();
  updateCounters(ev);
  state.stats.busyMs += performance.now() - t0;
}

// ---- experiments, lessons and their notes ----
// The latest note the run reached (followers see the same one at the same moment).
function showNote(note, status) {
  state.note = note || null;
  $('note-panel').hidden = !note;
  if (!note) return;
  $('note-title').textContent = note.title;
  $('note-text').textContent = note.text;
  $('note-continue').hidden = state.follow || !(note.pause && status === 'paused');
}

// Replaces this page's session with one that replays `experiment`.
async function startExperiment(experiment, name) {
  $('experiment-status').textContent = '';
  const r = await api('POST', '/api/sessions', { experiment, label: 'dashboard' });
  if (!r.ok) {
    $('experiment-status').textContent = `${name} was refused: ${(r.json && r.json.error) || `HTTP ${r.status}`}`;
    return false;
  }
  const old = { id: state.id, token: state.token };
  state.id = r.json.id;
  state.token = r.json.token;
  state.params = r.json.params;
  state.sensitivity = r.json.sensitivity;
  state.paramsVersion = r.json.params_version;
  state.metrics = r.json.metrics;
  state.timeScale = r.json.time_scale;
  $('time-scale').value = String(r.json.time_scale);
  state.buffer.clear();
  showComparison(r.json.comparison);
  showNote(r.json.note, r.json.status);
  showParams();
  openStream();
  $('experiment-status').textContent = `Replaying ${name}${experiment.title ? `: “${experiment.title}”` : ''}.`;
  // The page's old session is no longer shown: end it.
  if (old.id && old.token) fetch(`/api/sessions/${old.id}`, { method: 'DELETE', headers: { Authorization: `Bearer ${old.token}` } });
  return true;
}

async function openExperimentFile(file) {
  let experiment;
  try { experiment = JSON.parse(await file.text()); } catch (e) {
    $('experiment-status').textContent = `${file.name} is not JSON: ${e.message}`;
    return;
  }
  await startExperiment(experiment, file.name);
}

async function wireExperiments() {
  $('btn-download-experiment').addEventListener('click', async () => {
    const r = await fetch(`/api/sessions/${state.id}/experiment`);
    if (!r.ok) { $('experiment-status').textContent = `No experiment: HTTP ${r.status}`; return; }
    download(`usv-experiment-${state.id}.json`, 'application/json', await r.text());
  });
  $('open-experiment').addEventListener('change', () => { const f = $('open-experiment').files[0]; if (f) openExperimentFile(f); });
  document.addEventListener('dragover', (e) => { if (!state.follow) e.preventDefault(); });
  document.addEventListener('drop', (e) => {
    if (state.follow) return;
    e.preventDefault();
    const f = e.dataTransfer && e.dataTransfer.files[0];
    if (f) openExperimentFile(f);
  });
  $('note-continue').addEventListener('click', () => control({ action: 'resume' }));
  const lessons = await (await fetch('/api/lessons')).json();
  for (const l of lessons.lessons) {
    const o = new Option(l.title, l.id);
    o.title = l.description;
    $('lesson').append(o);
  }
  $('btn-lesson').addEventListener('click', async () => {
    const id = $('lesson').value;
    if (!id) return;
    const r = await fetch(`/api/lessons/${id}`);
    if (r.ok) await startExperiment(await r.json(), `the lesson ${id}`);
  });
}

// ---- the comparison lane ----
// The rows of the main | comparison | difference table: [label, metric, whole number?].
// The comparison table's rows from the schema's metric table (one per
// channel for a per-channel metric): [label, key, whole, settled]. The
// settled ones count from the settling time on: '–' before it.
function comparisonRows(metrics) {
  const unit = (u) => (u ? ` [${u === 'deg' ? '°' : u}]` : '');
  return metrics.columns.filter((c) => c.comparison).flatMap((c) => c.names.map((key, i) => [
    c.label.replace('#', c.per_channel ? metrics.channels[i].label : '') + unit(c.unit), key, c.whole, c.settled]));
}
// How the table writes a number (the browser test reads it back the same way).
const formatMetric = (v, whole) => (whole ? String(v) : Number(v.toPrecision(4)).toString());
const formatDiff = (v, whole) => (v > 0 ? '+' : '') + formatMetric(v, whole);

function overridesText(o) {
  return Object.entries(o).map(([k, v]) => `${k} = ${v}`).join(', ') || 'nothing (an identical twin)';
}

function showComparison(cmp) {
  state.comparison = cmp || null;
  state.cmpMetrics = cmp ? cmp.metrics : null;
  const before = state.plots.charts;
  state.plots.setComparison(!!cmp, !!cmp && 'scenario' in cmp.overrides);
  if (state.plots.charts !== before) state.dirty = true;
  $('cmp-table').hidden = !cmp;
  $('cmp-swap').disabled = state.follow || !cmp || cmp.status !== 'running';
  $('cmp-remove').disabled = state.follow || !cmp;
  if (!cmp) {
    $('cmp-status').textContent = 'No comparison: choose one above.';
    return;
  }
  const since = cmp.from_k > 0 ? ` It was set at t = ${(cmp.from_k * state.params.dt).toFixed(3)} s and shares the run before that.` : '';
  $('cmp-status').textContent = cmp.status === 'diverged'
    ? `The comparison (${overridesText(cmp.overrides)}) diverged and stopped: ${cmp.reason} The main ship goes on.`
    : `Comparing with the same ship where ${overridesText(cmp.overrides)}.${since}`;
  const m = state.metrics, c = cmp.metrics;
  if (!m || !c) return;
  const rows = $('cmp-rows');
  if (rows.children.length !== state.cmpRows.length) {
    rows.innerHTML = state.cmpRows.map(([label, key]) => `<tr data-metric="${key}"><th scope="row">${label}</th><td></td><td></td><td></td></tr>`).join('');
  }
  state.cmpRows.forEach(([, key, whole, settled], i) => {
    const cells = rows.children[i].children;
    const none = settled && (!m.error_samples || !c.error_samples);
    cells[1].textContent = none && !m.error_samples ? '–' : formatMetric(m[key], whole);
    cells[2].textContent = none && !c.error_samples ? '–' : formatMetric(c[key], whole);
    cells[3].textContent = none ? '–' : formatDiff(c[key] - m[key], whole);
  });
}

async function setComparison(method, body) {
  $('cmp-error').textContent = '';
  const r = await api(method, `/api/sessions/${state.id}/comparison`, body);
  if (!r.ok) {
    $('cmp-error').textContent = (r.json && r.json.error) || `HTTP ${r.status}`;
    return r;
  }
  if (method === 'DELETE') showComparison(null);
  else showComparison(r.json.comparison);
  updateUrl();
  return r;
}

function wireComparison() {
  $('cmp-unquantized').addEventListener('click', () => setComparison('PUT', { chi: 0 }));
  $('cmp-input-only').addEventListener('click', () => setComparison('PUT', { chi_psi: 0, chi_r: 0 }));
  $('cmp-half').addEventListener('click', () => {
    const p = state.params;
    setComparison('PUT', { chi_psi: p.chi_psi / 2, chi_r: p.chi_r / 2, chi_tau: p.chi_tau / 2 });
  });
  $('cmp-epsilon').addEventListener('click', () => {
    const v = $('cmp-epsilon-value').value.trim();
    setComparison('PUT', { epsilon: v === '' ? v : Number(v) });
  });
  $('cmp-epsilon-value').addEventListener('input', () => { $('cmp-epsilon-value').dataset.edited = '1'; });
  $('cmp-remove').addEventListener('click', () => setComparison('DELETE'));
  $('cmp-swap').addEventListener('click', async () => {
    $('cmp-error').textContent = '';
    const r = await api('POST', `/api/sessions/${state.id}/comparison/swap`, {});
    if (!r.ok) { $('cmp-error').textContent = (r.json && r.json.error) || `HTTP ${r.status}`; return; }
    state.buffer.swapUpTo(r.json.t);  // the samples held so far; later ones arrive swapped
    state.params = r.json.params;
    state.sensitivity = r.json.sensitivity;
    state.paramsVersion = r.json.params_version;
    showComparison(r.json.comparison);
    showParams();
    state.dirty = true;
  });
  $('cmp-show').addEventListener('change', () => { state.plots.setShowComparison($('cmp-show').checked); state.dirty = true; });
}

function updateCounters(ev) {
  const m = ev.metrics;
  $('sim-time').textContent = ev.t.toFixed(3);
  $('executions-tau').textContent = m.executions_tau;
  $('executions-q-tau').textContent = m.executions_q_tau;
  $('rms-error').textContent = m.error_samples ? m.rms_heading_error.toPrecision(3) : '–';
  // Per channel: messages, and per second of sim time over the last second
  // (the bits come from the server, which counts them over its last second).
  const lastS = Math.min(1, ev.t) || 1;
  for (const c of ['q_psi', 'q_r', 'q_tau']) {
    const id = c.replaceAll('_', '-');
    $(`messages-${id}`).textContent = m[`messages_${c}`];
    $(`bits-fixed-${id}`).textContent = Math.round(m[`bits_last_s_fixed_${c}`] / lastS);
    $(`bits-delta-${id}`).textContent = Math.round(m[`bits_last_s_delta_${c}`] / lastS);
  }
  const now = performance.now();
  state.history.push([now, ev.t, m.messages_q_psi, m.messages_q_r, m.messages_q_tau]);
  while (state.history.length > 2 && now - state.history[0][0] > 1000) state.history.shift();
  const [w0, t0, a0, b0, c0] = state.history[0];
  const dw = (now - w0) / 1000, dt = ev.t - t0;
  if (dw > 0.3 && dt > 0) {
    $('rtf').textContent = (dt / dw).toFixed(2);
    $('rate-q-psi').textContent = Math.round((m.messages_q_psi - a0) / dt);
    $('rate-q-r').textContent = Math.round((m.messages_q_r - b0) / dt);
    $('rate-q-tau').textContent = Math.round((m.messages_q_tau - c0) / dt);
  }
}

// ---- the lemmas ----
// "holds" when every sample of the window after the settling time is within
// its bound (with a relative slack of 1e-9 for rounding), else "exceeded".
function badge(id, text, holds) {
  const el = $(id);
  el.textContent = `${text}: ${holds ? 'holds' : 'exceeded'}`;
  el.className = `badge ${holds ? 'holds' : 'exceeded'}`;
}
function showLemmas(view) {
  const settle = state.params ? state.params.settle_time : 0;
  let l2 = true, l3 = true, xb = true, any = false;
  for (let i = 0; i < view.t.length; i++) {
    if (view.t[i] < settle) continue;
    any = true;
    if (view.eso_error_norm[i] > view.lemma2_bound[i] * (1 + 1e-9)) l2 = false;
    if (view.tau_gap[i] > view.tau_gap_bound[i] * (1 + 1e-9)) l3 = false;
    if (view.xbar2_gap[i] > view.xbar2_gap_bound[i] * (1 + 1e-9)) xb = false;
  }
  if (!any) {
    for (const id of ['badge-lemma2', 'badge-lemma3', 'badge-xbar2']) { $(id).textContent = 'after the settling time'; $(id).className = 'badge'; }
    return;
  }
  badge('badge-lemma2', 'Lemma 2', l2);
  badge('badge-lemma3', '(42)', l3);
  badge('badge-xbar2', '(36)', xb);
}

// ---- why Q(tau) chatters ----
const TERMS = [['tau_observer', 'the observer term −σ̂/b'], ['tau_filter', 'the filter term α̇/b'], ['tau_damping', 'the damping term −c₂η₂/b']];
function explainChatter(view) {
  const sens = state.sensitivity, p = state.params;
  if (sens && p) {
    const f = (v) => Number(v.toPrecision(3));
    $('sens-psi').textContent = f(sens.tau_per_level_psi);
    $('sens-psi-observer').textContent = f(sens.tau_per_level_psi_via_observer);
    $('sens-r').textContent = f(sens.tau_per_level_r);
    $('sens-tau-level').textContent = p.chi_tau;
  }
  // The largest contributor now: the term that moved most over the last second.
  const n = view.t.length;
  if (!n) return;
  const tMin = view.t[n - 1] - 1;
  let best = null, bestRange = -1;
  for (const [col, name] of TERMS) {
    let lo = Infinity, hi = -Infinity;
    for (let i = n - 1; i >= 0 && view.t[i] >= tMin; i--) { const v = view[col][i]; if (v < lo) lo = v; if (v > hi) hi = v; }
    if (hi - lo > bestRange) { bestRange = hi - lo; best = name; }
  }
  const levels = p && p.chi_tau > 0 ? ` (${Math.round(bestRange / p.chi_tau)} levels of Q(τ))` : '';
  $('chatter-sentence').textContent = `Over the last second ${best} moved τ most: by ${Number(bestRange.toPrecision(3))}°${levels}.`;
}

async function refreshSession() {
  const r = await api('GET', `/api/sessions/${state.id}`);
  if (!r.ok) return;
  state.params = r.json.params;
  state.sensitivity = r.json.sensitivity;
  state.paramsVersion = r.json.params_version;
  showPending(r.json.pending_on_reset);
  showParams();
  showComparison(r.json.comparison);
}

let reconnectTimer = null;
function openStream() {
  if (state.es) state.es.close();
  // About 250 samples per simulated second whatever the speed (up to the
  // server's 2000 a second), so the plots keep their density in sim time.
  const caps = state.streamCaps;
  const perSecond = Math.min(caps.samples_per_s_max, Math.round(caps.samples_per_s_default * Math.max(1, state.timeScale)));
  const es = new EventSource(`/api/sessions/${state.id}/stream?samples_per_s=${perSecond}`);
  state.es = es;
  es.onmessage = onEvent;
  es.onopen = () => banner('');
  es.addEventListener('gone', () => { es.close(); reconnect(); });
  es.onerror = () => {
    banner('Connection to the server lost: reconnecting…');
    // The browser retries by itself unless the server answered an error.
    if (es.readyState === EventSource.CLOSED) reconnect();
  };
}

function reconnect() {
  clearTimeout(reconnectTimer);
  banner('Connection to the server lost: reconnecting…');
  reconnectTimer = setTimeout(async () => {
    try {
      const r = await api('GET', `/api/sessions/${state.id}`);
      if (r.ok) { openStream(); return; }
      if (r.status === 404 && !state.follow) {
        // The server restarted or reclaimed the session: start again with the same setup.
        await createSession(nonDefaultParams());
        openStream();
        return;
      }
      if (r.status === 404) { banner('The followed session has ended.'); return; }
    } catch { /* server still down */ }
    reconnect();
  }, 1000);
}

async function createSession(params) {
  const r = await api('POST', '/api/sessions', { ...params, label: 'dashboard' });
  if (!r.ok) {
    // Parameters from a link that the server refuses: say so, and start from the defaults.
    if (r.status === 400 && Object.keys(params).length) {
      banner(`The link's parameters were refused (${r.json.error}); using the defaults.`);
      return createSession({});
    }
    throw new Error((r.json && r.json.error) || `HTTP ${r.status}`);
  }
  state.id = r.json.id;
  state.token = r.json.token;
  state.metrics = r.json.metrics;
  showComparison(r.json.comparison);
  state.params = r.json.params;
  state.sensitivity = r.json.sensitivity;
  state.paramsVersion = r.json.params_version;
  state.buffer.clear();
  showParams();
}

// ---- the ship ----
// The scene of the newest sample: its trail is the heading now and every
// trail_spacing_s back, as the server's frames and usv-snapshot draw it.
function liveScene(view) {
  const l = state.latest, { trail_spacing_s: spacing, trail_count: count } = state.ship;
  const trail = [];
  for (let i = view.t.length - 1, next = l.t; i >= 0 && trail.length < count; i--) {
    if (view.t[i] <= next + 1e-9) { trail.unshift(view.psi[i]); next -= spacing; }
  }
  const scene = { psi: l.psi, psi_d: l.psi_d, rudder: l.u, rudder_command: l.q_tau, rudder_limit: state.params.rudder_limit, r: l.r, trail };
  // The comparison ship, as long as it has a value (it stops where it diverged).
  if (state.comparison && state.buffer.length) {
    const j = state.buffer.end - 1, psi = state.buffer.cols.cmp_psi[j], u = state.buffer.cols.cmp_u[j];
    if (Number.isFinite(psi) && Number.isFinite(u)) scene.ghost = { psi, rudder: u };
  }
  return scene;
}

function showShip(scene) {
  const canvas = $('ship');
  const css = canvas.clientWidth || 360, dpr = window.devicePixelRatio || 1;
  if (canvas.width !== Math.round(css * dpr)) {
    canvas.width = Math.round(css * dpr);
    canvas.height = Math.round(css * dpr);
  }
  const b = drawShip(canvas, state.ship, scene);
  state.lastScene = scene;  // what the canvas shows (for the tests)
  $('ro-psi').textContent = scene.psi.toFixed(2);
  $('ro-psi-d').textContent = scene.psi_d.toFixed(2);
  $('ro-rudder').textContent = scene.rudder.toFixed(2);
  $('ro-limit').textContent = b.limit;
  $('ro-saturated').hidden = !b.saturated;
}

// Test hook: show `scene` instead of the live ship (null: back to live).
state.showScene = (scene) => {
  state.fixedScene = scene;
  if (scene) showShip(scene);
  else state.dirty = true;
};

// ---- drawing, once per animation frame ----
function frame() {
  requestAnimationFrame(frame);  // first: one bad frame must not end the loop
  const t0 = performance.now();
  if (state.dirty && state.latest && state.params) {
    state.dirty = false;
    const view = state.buffer.window(state.windowSeconds);
    if (!state.frozen) {
      state.plots.update(view, state.params.settle_time);
      explainChatter(view);
      if ($('lemmas-box').open) showLemmas(view);
    }
    if (!state.fixedScene) showShip(liveScene(view));
    state.stats.frames++;
  }
  state.stats.busyMs += performance.now() - t0;
}

// ---- buttons ----
async function control(body) {
  const r = await api('POST', `/api/sessions/${state.id}/control`, body);
  if (r.ok) {
    state.status = r.json.status;
    $('status').textContent = r.json.status;
    $('btn-pause').textContent = r.json.status === 'paused' ? 'Resume' : 'Pause';
    $('sim-time').textContent = r.json.t.toFixed(3);
    if (r.json.params_version !== state.paramsVersion) await refreshSession();
    showPending(r.json.pending_on_reset);
  } else {
    banner((r.json && r.json.error) || `HTTP ${r.status}`);
  }
  return r;
}

function wireButtons() {
  $('btn-pause').addEventListener('click', () => control({ action: state.status === 'paused' ? 'resume' : 'pause' }));
  $('btn-step').addEventListener('click', () => control({ action: 'step' }));
  $('btn-reset').addEventListener('click', () => { state.buffer.clear(); control({ action: 'reset' }); });
  $('time-scale').addEventListener('change', async () => {
    const r = await control({ time_scale: Number($('time-scale').value) });
    if (r.ok) {
      state.timeScale = r.json.time_scale;
      openStream();  // a new per-second sample budget for the new speed
    }
  });
  $('preset').addEventListener('change', async () => {
    const name = $('preset').value;
    if (!name) return;
    const change = Object.fromEntries(state.order.map((row) => [row.key, row.default]));
    Object.assign(change, PRESETS[name]);
    if (await patch(change, 'chi')) { state.buffer.clear(); await control({ action: 'reset' }); }
    $('preset').value = '';
  });
  $('window').addEventListener('change', () => { state.windowSeconds = Number($('window').value); state.dirty = true; });
  $('btn-freeze').addEventListener('click', () => {
    state.frozen = !state.frozen;
    $('btn-freeze').setAttribute('aria-pressed', String(state.frozen));
    $('btn-freeze').textContent = state.frozen ? 'Unfreeze plots' : 'Freeze plots';
    state.dirty = true;
  });
  $('btn-export-csv').addEventListener('click', () => download(`usv-samples-${state.id}.csv`, 'text/csv', state.buffer.toCsv(!!state.comparison)));
  $('btn-export-json').addEventListener('click', () =>
    download(`usv-params-${state.id}.json`, 'application/json', JSON.stringify(state.params, null, 2) + '\n'));
  $('btn-copy-link').addEventListener('click', () => navigator.clipboard && navigator.clipboard.writeText(location.href));
}

function enterFollowMode(id) {
  state.follow = true;
  state.id = id;
  const b = $('follow-banner');
  b.hidden = false;
  b.textContent = `Following session ${id} read-only: you see its run live but cannot change it.`;
  document.querySelectorAll('#panel-controls input, #panel-controls select, #btn-pause, #btn-step, #btn-reset, #compare-buttons button, #compare-buttons input, #cmp-swap, #cmp-remove, #open-experiment, #lesson, #btn-lesson')
    .forEach((el) => { el.disabled = true; });
}

async function main() {
  const schema = await (await fetch('/api/schema')).json();
  state.order = schema.params;
  state.ship = schema.ship;
  state.streamCaps = schema.stream;
  state.buffer = new SampleBuffer([...schema.stream.fields, ...schema.comparison.fields]);
  const ts = $('time-scale');
  for (const v of TIME_SCALES.filter((x) => x >= schema.time_scale.min && x <= schema.time_scale.max)) {
    ts.append(new Option(`${v}×`, String(v), false, v === schema.time_scale.default));
  }
  state.schema = Object.fromEntries(schema.params.map((r) => [r.key, r]));
  buildControls();
  wireButtons();
  wireComparison();
  await wireExperiments();
  state.plots = new Plots(window.uPlot, schema.columns);
  state.plots.onShown = () => { state.dirty = true; };
  state.paperParams = schema.paper;
  state.cmpRows = comparisonRows(schema.metrics);
  initBatchViews({ api, state, uPlot: window.uPlot, patch, setComparison });
  $('lemmas-box').addEventListener('toggle', () => { state.plots.resize(); state.dirty = true; });
  const follow = new URLSearchParams(location.search).get('session');
  if (follow) {
    enterFollowMode(follow);
    await refreshSession();
  } else {
    await createSession(paramsFromUrl());
  }
  openStream();
  requestAnimationFrame(frame);
}

main().catch((e) => banner(`Could not start: ${e.message}`));
