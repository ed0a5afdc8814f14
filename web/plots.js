// Sample buffer (typed-array columns, zero-copy windows) and the uPlot
// charts. The columns and their legends come from GET /api/schema; `err`
// (psi - psi_d, and cmp_err for the comparison) is the one column derived
// here. A sample the comparison has no value for holds NaN.
import { color } from './colors.js';

export const CMP = 'cmp_';
const DERIVED = ['err', 'lemma2_bound', 'cmp_err'];
const SHARED = ['t', 'psi_d', 'r_d'];
export class SampleBuffer {
  // `fields`: the stream's columns (schema.stream.fields), and the
  // comparison's (schema.comparison.fields).
  constructor(fields, capacity = 40000) {
    this.capacity = capacity;
    this.columns = [...fields, ...DERIVED];
    this.cols = Object.fromEntries(this.columns.map((c) => [c, new Float64Array(capacity * 2)]));
    this.start = 0;
    this.end = 0;
  }
  clear() { this.start = this.end = 0; }
  // Lemma 2's bound in force (it grows with f*, the largest |f'| so far): a column, for the plot.
  lemma2Bound = NaN;
  get length() { return this.end - this.start; }
  lastT() { return this.length ? this.cols.t[this.end - 1] : -Infinity; }
  // Appends the stream's columnar samples; keeps `keepSeconds` of history.
  append(samples, keepSeconds) {
    const n = samples.t.length;
    if (this.end + n > this.cols.t.length) this.compact();
    for (let i = 0; i < n; i++) {
      const j = this.end++;
      for (const c of this.columns) {
        if (DERIVED.includes(c)) continue;
        const v = samples[c] ? samples[c][i] : null;
        this.cols[c][j] = v === null ? NaN : v;  // null: the comparison has no value here
      }
      this.cols.err[j] = samples.psi[i] - samples.psi_d[i];
      this.cols.cmp_err[j] = this.cols.cmp_psi ? this.cols.cmp_psi[j] - samples.psi_d[i] : NaN;
      this.cols.lemma2_bound[j] = this.lemma2Bound;
    }
    const tMin = this.lastT() - keepSeconds;
    while (this.start < this.end && this.cols.t[this.start] < tMin) this.start++;
    if (this.length > this.capacity) this.start = this.end - this.capacity;
  }
  // Exchanges the main and the comparison columns of the samples up to time
  // t (a swap of the two loops: later samples arrive swapped already).
  swapUpTo(t) {
    let stop = this.start;
    while (stop < this.end && this.cols.t[stop] <= t) stop++;
    for (const c of this.columns) {
      const main = c.slice(CMP.length);
      // Time and the desired heading are the same for both loops.
      if (!c.startsWith(CMP) || !this.cols[main] || SHARED.includes(main)) continue;
      const a = this.cols[main], b = this.cols[c];
      for (let j = this.start; j < stop; j++) { const x = a[j]; a[j] = b[j]; b[j] = x; }
    }
  }
  compact() {
    for (const c of this.columns) this.cols[c].copyWithin(0, this.start, this.end);
    this.end -= this.start;
    this.start = 0;
  }
  // The columns over the last `seconds`, as views (no copies).
  window(seconds) {
    const tMin = this.lastT() - seconds;
    // Binary search for the first sample inside the window.
    let lo = this.start, hi = this.end;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (this.cols.t[mid] < tMin) lo = mid + 1; else hi = mid;
    }
    return Object.fromEntries(this.columns.map((c) => [c, this.cols[c].subarray(lo, this.end)]));
  }
  // With `comparison` false, the comparison's columns are left out.
  toCsv(comparison = true) {
    const cols = comparison ? this.columns : this.columns.filter((c) => !c.startsWith(CMP));
    const rows = [cols.join(',')];
    for (let j = this.start; j < this.end; j++) rows.push(cols.map((c) => this.cols[c][j]).join(','));
    return rows.join('\n') + '\n';
  }
}

// Min/max per bucket of the time axis: two points a bucket for every column,
// sharing one time array (uPlot's series share x).
export function envelope(view, cols, buckets) {
  const n = view.t.length;
  if (n <= 2 * buckets) return view;
  const out = { t: new Float64Array(2 * buckets) };
  for (const c of cols) out[c] = new Float64Array(2 * buckets);
  let i = 0;
  for (let b = 0; b < buckets; b++) {
    // Equal counts per bucket: the samples are evenly spaced in time.
    const stop = b === buckets - 1 ? n : Math.ceil(((b + 1) * n) / buckets);
    out.t[2 * b] = view.t[i];
    out.t[2 * b + 1] = view.t[stop - 1];
    for (const c of cols) {
      const y = view[c];
      let lo = Infinity, hi = -Infinity;
      for (let j = i; j < stop; j++) { const v = y[j]; if (v < lo) lo = v; if (v > hi) hi = v; }
      // A bucket without values (NaN only) stays a gap.
      out[c][2 * b] = lo === Infinity ? NaN : lo;
      out[c][2 * b + 1] = hi === -Infinity ? NaN : hi;
    }
    i = stop;
  }
  return out;
}

// Which columns each chart draws, in which colour (a variable of
// web/style.css; shown: false hides a series until its legend entry is clicked).
const PLOTS = [
  { id: 'plot-heading', series: [['psi', 'fg'], ['psi_d', 'ok'], ['q_psi', 'accent']] },
  { id: 'plot-rate', series: [['r', 'fg'], ['r_d', 'ok'], ['q_r', 'accent']] },
  { id: 'plot-error', series: [['err', 'accent']] },
  { id: 'plot-eso', series: [['sigma_hat', 'cyan'], ['f', 'fg']] },
  { id: 'plot-rudder', series: [['tau', 'muted'], ['q_tau', 'accent'], ['tau_bar', 'ok', false]] },
  { id: 'plot-terms', series: [['tau_observer', 'cyan'], ['tau_filter', 'accent'], ['tau_damping', 'ok']] },
  // The lemmas hold after the transient: these two draw from the settling time on.
  { id: 'plot-lemma2', settled: true, series: [['eso_error_norm', 'cyan'], ['lemma2_bound', 'ok']] },
  { id: 'plot-lemma3', settled: true, series: [['tau_gap', 'accent'], ['tau_gap_bound', 'ok'], ['xbar2_gap', 'fg'], ['xbar2_gap_bound', 'muted']] },
  // The link's panel: each receiver's value over what its sender sent (the
  // receivers' columns come only while the link is on: gaps otherwise).
  { id: 'plot-link-psi', link: true, series: [['q_psi', 'accent'], ['rx_psi', 'cyan']] },
  { id: 'plot-link-tau', link: true, series: [['q_tau', 'accent'], ['rx_tau', 'cyan']] },
];
const DERIVED_LABELS = { err: 'ψ − ψd', lemma2_bound: 'bound (33)' };
// The comparison's series: the same colour, lighter (half opaque). Dashed
// would say the same, but a dashed stroke costs the canvas far more: with a
// comparison over the whole 60 s window the main thread was busy 64-77% of
// the time dashed against 57% lighter (docs/BENCHMARKS.md).
const lighter = (hex) => `${hex}80`;
// uPlot draws null as a gap; the buffer holds NaN where there is no value.
const gaps = (a) => Array.from(a, (v) => (Number.isNaN(v) ? null : v));

export class Plots {
  // `columns`: the schema's column table (name, unit, label, description).
  constructor(uPlot, columns) {
    this.uPlot = uPlot;
    const byName = Object.fromEntries(columns.map((c) => [c.name, c]));
    this.label = (name) => DERIVED_LABELS[name] || byName[name].label;
    this.comparison = false;   // the charts hold the comparison's series
    this.cmpDesired = false;   // ... and its own desired heading (a scenario of its own)
    this.showComparison = true;  // and draw them
    this.build();
    window.addEventListener('resize', () => this.resize());
    // A chart off the screen is not redrawn; it catches up when it scrolls in.
    this.onShown = null;
    if (window.IntersectionObserver) {
      this.observer = new IntersectionObserver((entries) => {
        for (const e of entries) {
          const c = this.charts.find((x) => x.el === e.target);
          if (!c) continue;
          c.visible = e.isIntersecting;
          c.el.dataset.onScreen = String(c.visible);
          if (c.visible && c.stale && this.onShown) this.onShown();
        }
      });
      for (const c of this.charts) this.observer.observe(c.el);
    }
  }
  // Every chart, with the comparison's series (lighter, own legend entries)
  // after the main ones when this.comparison is set.
  build() {
    const label = this.label, uPlot = this.uPlot;
    const old = this.charts || [];
    this.charts = PLOTS.map((p, index) => {
      const el = document.getElementById(p.id);
      const main = p.series.map(([name, hue, show]) => ({ name, stroke: color(hue), show: show !== false, label: label(name) }));
      // The desired heading is the main loop's unless the comparison has its own scenario.
      const own = (name) => name !== 'lemma2_bound' && (this.cmpDesired || !SHARED.includes(name));
      const cmp = !this.comparison || p.link ? [] : p.series.filter(([name]) => own(name)).map(([name, hue, show]) => ({
        name: CMP + name, stroke: lighter(color(hue)), show: show !== false && this.showComparison, label: `${label(name)} cmp`, cmp: true }));
      const all = [...main, ...cmp];
      const opts = {
        width: Math.max(300, el.clientWidth),
        height: 200,
        scales: { x: { time: false } },
        axes: [
          { stroke: color('muted'), grid: { stroke: color('grid') }, label: 't [s]' },
          { stroke: color('muted'), grid: { stroke: color('grid') }, size: 60 },
        ],
        series: [{ label: 't', value: (u, v) => (v == null ? '–' : v.toFixed(3)) },
          ...all.map((s) => ({ label: s.label, stroke: s.stroke, width: 1, show: s.show, points: { show: false },
            value: (u, v) => (v == null ? '–' : v.toPrecision(5)) }))],
        legend: { live: true },
        cursor: { drag: { x: false, y: false } },
      };
      // The chart's series and what it draws, on its element (data-series,
      // data-shown, data-points, data-from): a reader or a test need not open
      // the canvas or the chart object.
      opts.hooks = { setSeries: [(u) => describeShown(el, u, all)] };
      if (old[index]) old[index].chart.destroy();
      const chart = new uPlot(opts, [[], ...all.map(() => [])], el);
      el.dataset.series = all.map((s) => s.name).join(' ');
      describeShown(el, chart, all);
      el.dataset.points = '0';
      const prev = old[index];
      el.dataset.onScreen = String(prev ? prev.visible : true);
      return { chart, cols: all.map((s) => s.name), cmpIndex: all.flatMap((s, i) => (s.cmp ? [i + 1] : [])),
        el, visible: prev ? prev.visible : true, stale: true, settled: !!p.settled, sparse: !!p.link };
    });
  }
  // Adds or removes the comparison's series (the charts are rebuilt);
  // `desired`: the comparison follows a desired heading of its own.
  setComparison(on, desired = false) {
    if (on === this.comparison && desired === this.cmpDesired) return;
    this.comparison = on;
    this.cmpDesired = desired;
    this.build();
  }
  // Shows or hides every comparison series at once (the one control).
  setShowComparison(show) {
    this.showComparison = show;
    for (const c of this.charts) for (const i of c.cmpIndex) c.chart.setSeries(i, { show });
  }
  resize() {
    for (const { chart, el } of this.charts) chart.setSize({ width: Math.max(300, el.clientWidth), height: 200 });
  }
  // Redraws every chart on the screen from `view`: the samples of each two
  // pixel columns are reduced to their min and max (one point a pixel), so
  // spikes (rudder chatter) survive.
  update(view, settleTime = 0) {
    let settled = null;  // the window from the settling time on, made once
    for (const c of this.charts) {
      if (!c.visible) {
        c.stale = true;
        continue;
      }
      if (c.settled && !settled) {
        let i = 0;
        while (i < view.t.length && view.t[i] < settleTime) i++;
        settled = Object.fromEntries(Object.keys(view).map((k) => [k, view[k].subarray(i)]));
      }
      const d = envelope(c.settled ? settled : view, c.cols, Math.max(100, Math.floor((c.el.clientWidth || 600) / 2)));
      // With a comparison, any column may have samples without a value (NaN).
      c.chart.setData([d.t, ...c.cols.map((col) => (this.comparison || c.sparse ? gaps(d[col]) : d[col]))]);
      c.el.dataset.points = String(d.t.length);
      c.el.dataset.from = d.t.length ? String(d.t[0]) : '';
      c.stale = false;
    }
  }
}

// Which of a chart's series are shown, by column name, on its element.
function describeShown(el, chart, all) {
  el.dataset.shown = all.filter((s, i) => chart.series[i + 1].show).map((s) => s.name).join(' ');
}
