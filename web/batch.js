// The two batch views: "Reproduce the paper" (POST /api/runs) and the
// trade-off map (POST /api/sweeps, progress over SSE). Both run on the server
// beside the live session and leave it alone until a point is clicked.
import { downloadText, downloadUrl } from './download.js';
import { $, refusal } from './store.js';
import { color } from './colors.js';

// ---- reproduce the paper ----

// The paper's printed execution counts (section 3 of the paper; docs/MODEL.md, section 9b).
const PAPER_COUNTS = { 'paper-1': { a: 11854, b: 1463 }, 'paper-2': { a: 14437, b: 1965 } };
// The four quantization cases of docs/MODEL.md, section 9b: every step given, so none is left to chi.
const CASES = [
  ['a', '(a) no quantization', { chi_psi: 0, chi_r: 0, chi_tau: 0 }],
  ['b', '(b) all three channels at 0.002 (the paper)', { chi_psi: 0.002, chi_r: 0.002, chi_tau: 0.002 }],
  ['c', '(c) only the input Q(τ) at 0.002', { chi_psi: 0, chi_r: 0, chi_tau: 0.002 }],
  ['d', '(d) only the states Q(ψ), Q(r) at 0.002', { chi_psi: 0.002, chi_r: 0.002, chi_tau: 0 }],
];
// Colours (web/style.css's variables) that read on the dark page and on paper alike.
const PAPER_PLOTS = {
  heading: [['psi', 'paper-blue', 'ψ'], ['psi_d', 'paper-green', 'ψd']],
  error: [['heading_error', 'paper-orange', 'ψ − ψd']],
  eso: [['sigma_hat', 'paper-blue', 'σ̂'], ['f', 'paper-red', 'f']],
  rudder: [['tau', 'paper-grey', 'τ'], ['q_tau', 'paper-orange', 'Q(τ)']],
};
const PAPER_COLUMNS = [...new Set(Object.values(PAPER_PLOTS).flat().map(([c]) => c))];
const fmt = (v) => (Number.isInteger(v) ? v.toLocaleString('en') : Number(v.toPrecision(4)).toString());


export function initBatchViews(ctx) {
  const { api, state, uPlot } = ctx;
  const paper = { charts: {}, data: null, scenario: null, summaries: null };

  function drawPaper(traj) {
    $('paper-figures').hidden = false;
    for (const [name, series] of Object.entries(PAPER_PLOTS)) {
      const el = $(`paper-plot-${name}`);
      const data = [traj.t, ...series.map(([c]) => traj[c])];
      el.dataset.points = String(traj.t.length);  // what the figure draws, for a reader of the page
      if (paper.charts[name]) {
        paper.charts[name].setData(data);
        continue;
      }
      paper.charts[name] = new uPlot({
        width: Math.max(300, el.clientWidth), height: 220, scales: { x: { time: false } },
        axes: [{ stroke: color('muted'), grid: { stroke: color('grid') }, label: 't [s]' }, { stroke: color('muted'), grid: { stroke: color('grid') }, size: 60 }],
        series: [{ label: 't' }, ...series.map(([, hue, label]) => ({ label, stroke: color(hue), width: 1, points: { show: false } }))],
        cursor: { drag: { x: false, y: false } },
      }, data, el);
    }
  }

  function paperTable(scenario, summaries) {
    const printed = PAPER_COUNTS[scenario];
    $('paper-rows').innerHTML = CASES.map(([id, label]) => {
      const s = summaries[id];
      return `<tr data-case="${id}"><th scope="row">${label}</th><td>${fmt(s.executions_tau)}</td><td>${fmt(s.executions_q_tau)}</td>` +
        `<td>${fmt(s.messages_q_tau)}</td><td>${fmt(s.rms_heading_error)}</td><td>${printed[id] ? fmt(printed[id]) : '–'}</td></tr>`;
    }).join('');
    $('paper-table').hidden = false;
  }

  async function runPaper(scenario) {
    $('paper-status').textContent = 'running…';
    const base = { ...state.paperParams, scenario };
    // One after the other: the server answers a few batch runs at a time.
    const answers = [];
    for (const [id, , steps] of CASES) {
      answers.push(await api('POST', '/api/runs', id === 'b'
        ? { ...base, ...steps, columns: PAPER_COLUMNS, points: 2000 }
        : { ...base, ...steps, columns: ['psi'], points: 2 }));
    }
    const failed = answers.find((r) => !r.ok);
    if (failed) {
      $('paper-status').textContent = `The server refused: ${(failed.json && failed.json.error) || failed.status}`;
      return;
    }
    paper.scenario = scenario;
    paper.summaries = Object.fromEntries(CASES.map(([id], i) => [id, answers[i].json.summary]));
    paper.data = answers[1].json.trajectory;
    drawPaper(paper.data);
    paperTable(scenario, paper.summaries);
    $('paper-print').disabled = false;
    $('paper-status').textContent = `${scenario}: 4 runs of ${base.duration} s, done.`;
  }

  $('paper-1').addEventListener('click', () => runPaper('paper-1'));
  $('paper-2').addEventListener('click', () => runPaper('paper-2'));
  document.querySelectorAll('#paper-figures [data-png]').forEach((b) => b.addEventListener('click', () => {
    const chart = paper.charts[b.dataset.png];
    if (!chart) return;
    // The chart's canvas over the page's background (it is drawn transparent).
    const src = chart.ctx.canvas, c = document.createElement('canvas');
    c.width = src.width;
    c.height = src.height;
    const g = c.getContext('2d');
    g.fillStyle = color('plot-bg');
    g.fillRect(0, 0, c.width, c.height);
    g.drawImage(src, 0, 0);
    downloadUrl(`usv-${paper.scenario}-${b.dataset.png}.png`, c.toDataURL('image/png'));
  }));
  document.querySelectorAll('#paper-figures [data-csv]').forEach((b) => b.addEventListener('click', () => {
    if (!paper.data) return;
    const cols = ['t', ...PAPER_PLOTS[b.dataset.csv].map(([c]) => c)];
    const rows = [cols.join(',')];
    for (let i = 0; i < paper.data.t.length; i++) rows.push(cols.map((c) => paper.data[c][i]).join(','));
    downloadText(`usv-${paper.scenario}-${b.dataset.csv}.csv`, 'text/csv', rows.join('\n') + '\n');
  }));
  $('paper-print').addEventListener('click', () => {
    document.body.classList.add('print-paper');
    window.print();
  });
  window.addEventListener('afterprint', () => document.body.classList.remove('print-paper'));

  // ---- the trade-off map ----
  const sweep = { id: null, token: null, rows: [], columns: [], status: null, total: 0, done: 0, es: null, axes: [], current: null, chart: null, order: [],
    finished: false, drawnAt: null };
  const numeric = state.order.filter((r) => r.type === 'number');
  for (const sel of ['sw-key', 'sw-key2']) for (const r of numeric) $(sel).append(new Option(r.key, r.key));
  $('sw-key').value = 'chi';
  $('sw-key2').value = 'epsilon';
  $('sw-grid').addEventListener('change', () => {
    for (const id of ['sw-key2', 'sw-start2', 'sw-stop2', 'sw-count2', 'sw-spacing2']) $(id).disabled = !$('sw-grid').checked;
  });
  const axis = (n) => ({ key: $(`sw-key${n}`).value, start: Number($(`sw-start${n}`).value), stop: Number($(`sw-stop${n}`).value),
    count: Number($(`sw-count${n}`).value), spacing: $(`sw-spacing${n}`).value });
  const col = (name) => sweep.columns.indexOf(name);
  const cell = (row, name) => row[col(name)];

  // The x and y of a row for the scatter.
  function metric(row, name) {
    if (name === 'messages_per_s') {
      const seconds = cell(row, 'steps') * state.params.dt;
      return (cell(row, 'messages_q_psi') + cell(row, 'messages_q_r') + cell(row, 'messages_q_tau')) / (seconds || 1);
    }
    return cell(row, name);
  }
  const metricOf = (summary, name) => (name === 'messages_per_s'
    ? (summary.messages_q_psi + summary.messages_q_r + summary.messages_q_tau) / (summary.duration_s || 1)
    : name.startsWith('bits_per_s_') ? ['q_psi', 'q_r', 'q_tau'].reduce((s, c) => s + summary[`${name}_${c}`], 0) : summary[name]);

  function drawScatter() {
    const xName = $('sw-x').value, yName = $('sw-y').value, logx = $('sw-logx').checked, logy = $('sw-logy').checked;
    const ok = (v, log) => Number.isFinite(v) && (!log || v > 0);
    const pts = [];
    sweep.rows.forEach((row, i) => {
      if (!row || cell(row, 'diverged')) return;
      const x = metric(row, xName), y = metric(row, yName);
      if (ok(x, logx) && ok(y, logy)) pts.push({ x, y, i });
    });
    if (sweep.current) {
      const x = metricOf(sweep.current, xName), y = metricOf(sweep.current, yName);
      if (ok(x, logx) && ok(y, logy)) pts.push({ x, y, i: -1 });
    }
    pts.sort((a, b) => a.x - b.x || a.y - b.y);
    // The Pareto front: no other run has both less channel use and less error.
    let best = Infinity;
    const front = new Set();
    for (const p of pts) if (p.i >= 0 && p.y < best) { best = p.y; front.add(p); }
    sweep.order = pts.map((p) => p.i);
    sweep.front = pts.filter((p) => front.has(p)).map((p) => p.i);
    const data = [pts.map((p) => p.x), pts.map((p) => (p.i >= 0 ? p.y : null)), pts.map((p) => (front.has(p) ? p.y : null)),
      pts.map((p) => (p.i < 0 ? p.y : null))];
    const el = $('sw-scatter');
    el.hidden = false;
    if (sweep.chart) sweep.chart.destroy();
    const none = () => null;
    sweep.chart = new uPlot({
      width: Math.max(300, el.clientWidth), height: 320,
      scales: { x: { time: false, distr: logx ? 3 : 1 }, y: { distr: logy ? 3 : 1 } },
      axes: [{ stroke: color('muted'), grid: { stroke: color('grid') }, label: $('sw-x').selectedOptions[0].text },
        { stroke: color('muted'), grid: { stroke: color('grid') }, size: 70, label: `${$('sw-y').selectedOptions[0].text} [°]`,
          values: (u, ticks) => ticks.map((v) => Number(v.toPrecision(3))) }],
      series: [{ label: 'x' },
        { label: 'runs', stroke: color('cyan'), paths: none, points: { show: true, size: 6, fill: color('cyan') } },
        { label: 'Pareto front', stroke: color('ok'), width: 2, spanGaps: true, points: { show: true, size: 8, fill: color('ok') } },
        { label: 'your setting', stroke: color('accent'), paths: none, points: { show: true, size: 12, fill: color('accent') } }],
      cursor: { drag: { x: false, y: false } },
      hooks: { draw: [(u) => placeRuns(u, pts)] },
    }, data, el);
    sweep.chart.over.addEventListener('click', (e) => {
      const idx = sweep.chart.cursor.idx;
      if (idx != null && sweep.order[idx] >= 0) pick(sweep.order[idx], e.shiftKey);
    });
  }
  // Where each run is drawn, in CSS pixels of the plot area, once the chart
  // has drawn (its scales are set then), onto the table's rows.
  function placeRuns(u, pts) {
    sweep.drawnAt = new Map(pts.filter((p) => p.i >= 0).map((p) => [p.i, [u.valToPos(p.x, 'x'), u.valToPos(p.y, 'y')]]));
    placeRows();
  }
  function placeRows() {
    for (const tr of $('sw-runs-rows').children) {
      const at = sweep.drawnAt && sweep.drawnAt.get(Number(tr.dataset.run));
      if (at && Number.isFinite(at[0]) && Number.isFinite(at[1])) { tr.dataset.x = String(at[0]); tr.dataset.y = String(at[1]); } else {
        delete tr.dataset.x;
        delete tr.dataset.y;
      }
    }
  }

  // A colour from dark blue to yellow for t in [0, 1].
  const ramp = (t) => `hsl(${Math.round(240 - 180 * t)}, 80%, ${Math.round(25 + 40 * t)}%)`;
  function drawHeatmap() {
    const canvas = $('sw-heatmap');
    canvas.hidden = false;
    const g = canvas.getContext('2d');
    const [a0, a1] = sweep.axes;
    const name = $('sw-metric').value;
    const W = canvas.width, H = canvas.height, left = 90, bottom = 50, top = 10, right = 110;
    const cw = (W - left - right) / a1.count, ch = (H - top - bottom) / a0.count;
    const vals = sweep.rows.filter((r) => r && !cell(r, 'diverged')).map((r) => metric(r, name)).filter((v) => v > 0);
    const lo = Math.min(...vals), hi = Math.max(...vals), log = lo > 0 && hi / lo > 20;
    const scale = (v) => (hi === lo ? 0.5 : log ? Math.log(v / lo) / Math.log(hi / lo) : (v - lo) / (hi - lo));
    g.fillStyle = color('plot-bg');
    g.fillRect(0, 0, W, H);
    sweep.rows.forEach((row, n) => {
      const i = Math.floor(n / a1.count), j = n % a1.count;
      const x = left + j * cw, y = top + (a0.count - 1 - i) * ch;
      if (!row) return;
      if (cell(row, 'diverged')) {  // diverged: grey with a cross
        g.fillStyle = color('plot-none');
        g.fillRect(x, y, cw - 1, ch - 1);
        g.strokeStyle = color('paper-red');
        g.beginPath(); g.moveTo(x + 3, y + 3); g.lineTo(x + cw - 4, y + ch - 4); g.moveTo(x + cw - 4, y + 3); g.lineTo(x + 3, y + ch - 4); g.stroke();
        return;
      }
      g.fillStyle = ramp(Math.min(1, Math.max(0, scale(metric(row, name)))));
      g.fillRect(x, y, cw - 1, ch - 1);
    });
    g.fillStyle = color('plot-label');
    g.font = '12px sans-serif';
    const v0 = (i) => cell(sweep.rows[i * a1.count] || [], a0.key), v1 = (j) => cell(sweep.rows[j] || [], a1.key);
    for (let j = 0; j < a1.count; j += Math.ceil(a1.count / 8)) if (sweep.rows[j]) g.fillText(fmt(v1(j)), left + j * cw, H - bottom + 16);
    for (let i = 0; i < a0.count; i += Math.ceil(a0.count / 8)) if (sweep.rows[i * a1.count]) g.fillText(fmt(v0(i)), 4, top + (a0.count - i - 0.5) * ch);
    g.fillText(`${a1.key} →`, left, H - 12);
    g.fillText(`↑ ${a0.key}`, 4, H - 12);
    for (let k = 0; k <= 10; k++) { g.fillStyle = ramp(k / 10); g.fillRect(W - right + 20, top + (10 - k) * (H - top - bottom) / 11, 18, (H - top - bottom) / 11); }
    g.fillStyle = color('plot-label');
    if (vals.length) { g.fillText(fmt(hi), W - right + 42, top + 12); g.fillText(fmt(lo), W - right + 42, H - bottom); }
    g.fillText(log ? 'log scale' : 'linear', W - right + 20, H - bottom + 16);
    g.fillStyle = color('plot-none'); g.fillRect(W - right + 20, H - bottom + 24, 18, 12);
    g.fillStyle = color('plot-label'); g.fillText('diverged', W - right + 42, H - bottom + 34);
    sweep.cell = { left, top, cw, ch };
    // Each cell's centre, in CSS pixels of the canvas, for the table.
    const r = canvas.getBoundingClientRect(), kx = r.width / W, ky = r.height / H;
    sweep.drawnAt = new Map(sweep.rows.flatMap((row, n) => (row ? [[n, [
      (left + (n % a1.count + 0.5) * cw) * kx, (top + (a0.count - 1 - Math.floor(n / a1.count) + 0.5) * ch) * ky]]] : [])));
  }
  $('sw-heatmap').addEventListener('click', (e) => {
    if (!sweep.cell || sweep.axes.length < 2) return;
    const r = $('sw-heatmap').getBoundingClientRect(), sx = $('sw-heatmap').width / r.width, sy = $('sw-heatmap').height / r.height;
    const j = Math.floor(((e.clientX - r.left) * sx - sweep.cell.left) / sweep.cell.cw);
    const i = sweep.axes[0].count - 1 - Math.floor(((e.clientY - r.top) * sy - sweep.cell.top) / sweep.cell.ch);
    if (i >= 0 && j >= 0 && i < sweep.axes[0].count && j < sweep.axes[1].count) pick(i * sweep.axes[1].count + j, e.shiftKey);
  });

  function redraw() {
    if (!sweep.columns.length) return;
    if (sweep.axes.length === 2) { $('sw-scatter').hidden = true; drawHeatmap(); } else { $('sw-heatmap').hidden = true; drawScatter(); }
    if (sweep.finished) runsTable();
  }

  // The runs as a table under the picture, once the sweep has ended: each its
  // swept values and metrics, a button to load it and one to compare, and
  // where the picture draws it (data-x, data-y; no position: not drawn).
  function runsTable() {
    const xName = $('sw-x').value, yName = $('sw-y').value, metricName = $('sw-metric').value;
    const shown = sweep.axes.length === 2 ? [metricName] : [xName, yName];
    $('sw-runs-head').replaceChildren(...[...sweep.axes.map((a) => a.key), ...shown, 'diverged', ''].map((t) => {
      const th = document.createElement('th');
      th.scope = 'col';
      th.textContent = t;
      return th;
    }));
    const body = $('sw-runs-rows');
    body.replaceChildren(...sweep.rows.flatMap((row, n) => {
      if (!row) return [];
      const tr = document.createElement('tr');
      tr.dataset.run = String(n);
      const diverged = !!cell(row, 'diverged');
      for (const v of [...sweep.axes.map((a) => cell(row, a.key)), ...shown.map((m) => (diverged ? NaN : metric(row, m)))]) {
        const td = document.createElement('td');
        td.textContent = Number.isFinite(v) ? fmt(v) : '–';
        tr.append(td);
      }
      const d = document.createElement('td');
      d.textContent = diverged ? 'yes' : '';
      const buttons = document.createElement('td');
      for (const [text, cmp] of [['Load', false], ['Compare', true]]) {
        const b = document.createElement('button');
        b.type = 'button';
        b.textContent = text;
        b.addEventListener('click', () => pick(n, cmp));
        buttons.append(b);
      }
      tr.append(d, buttons);
      return [tr];
    }));
    placeRows();
    $('sw-runs-box').hidden = false;
  }
  for (const id of ['sw-x', 'sw-y', 'sw-logx', 'sw-logy', 'sw-metric']) $(id).addEventListener('change', redraw);

  // Loads the row's swept values into the live session, or (shift) into the comparison.
  async function pick(n, toComparison) {
    const row = sweep.rows[n];
    if (!row) return;
    const change = Object.fromEntries(sweep.axes.map((a) => [a.key, cell(row, a.key)]));
    const text = Object.entries(change).map(([k, v]) => `${k} = ${fmt(v)}`).join(', ');
    if (state.follow) { $('sw-picked').textContent = `${text} (following: read-only)`; return; }
    const ok = toComparison ? (await ctx.setComparison('PUT', change)).ok : await ctx.patch(change, sweep.axes[0].key);
    $('sw-picked').textContent = ok ? `Loaded ${text} into ${toComparison ? 'the comparison' : 'your live run'}.` : `Could not load ${text}.`;
  }

  function finish(status) {
    if (sweep.es) { sweep.es.close(); sweep.es = null; }
    $('sw-run').disabled = false;
    $('sw-cancel').disabled = true;
    sweep.status = status;
    sweep.finished = true;
    $('sw-csv').hidden = false;
    $('sw-status').textContent = `${sweep.done} of ${sweep.total} runs ${status === 'done' ? 'done' : status}.`;
    redraw();
  }

  $('sw-run').addEventListener('click', async () => {
    $('sw-error').textContent = '';
    const axes = [axis('')];
    if ($('sw-grid').checked) axes.push(axis('2'));
    const r = await api('POST', '/api/sweeps', { ...state.params, axes });
    if (!r.ok) { $('sw-error').textContent = refusal(r); return; }
    Object.assign(sweep, { id: r.json.id, token: r.json.token, columns: r.json.columns, total: r.json.total, done: 0,
      rows: new Array(r.json.total).fill(null), status: r.json.status, axes, current: null, finished: false, drawnAt: null });
    $('sw-csv').href = `/api/sweeps/${sweep.id}?format=csv`;
    $('sw-csv').hidden = true;
    $('sw-runs-box').hidden = true;
    $('sw-run').disabled = true;
    $('sw-cancel').disabled = false;
    $('sw-progress').max = sweep.total;
    $('sw-progress').value = 0;
    // The live run's own point, for the scatter.
    api('POST', '/api/runs', { ...state.params, columns: ['psi'], points: 2 }).then((c) => { if (c.ok) { sweep.current = c.json.summary; } });
    const es = new EventSource(`/api/sweeps/${sweep.id}/events`);
    sweep.es = es;
    es.onmessage = (m) => {
      const ev = JSON.parse(m.data);
      ev.rows.forEach((row, k) => { sweep.rows[ev.rows_from + k] = row; });
      sweep.done = ev.done;
      $('sw-progress').value = ev.done;
      $('sw-status').textContent = `${ev.done} of ${ev.total} runs…`;
      if (ev.status === 'done' || ev.status === 'cancelled') finish(ev.status);
      else if (sweep.axes.length === 1 && ev.rows.length) redraw();
    };
    es.onerror = () => { if (es.readyState === EventSource.CLOSED && sweep.es === es) finish('interrupted'); };
  });

  $('sw-cancel').addEventListener('click', async () => {
    const r = await fetch(`/api/sweeps/${sweep.id}`, { method: 'DELETE', headers: { Authorization: `Bearer ${sweep.token}` } });
    if (r.ok) {
      const j = await r.json();
      j.rows.forEach((row, k) => { sweep.rows[j.rows_from + k] = row; });
      sweep.done = j.done;
      finish('cancelled');
    }
  });
}
