// The comparison panel: a second ship beside the main one (the same run
// with some parameters overridden), its status, and the table of both
// ships' metrics and their difference, built from the schema's metric table.
import { $, state, api, applyAnswer, onAnswer, onStreamEvent, refusal } from './store.js';
import { updateUrl } from './controls.js';

// The comparison table's rows from the schema's metric table (one per
// channel for a per-channel metric): [label, key, whole, settled]. The
// settled ones count from the settling time on: '–' before it.
export function comparisonRows(metrics) {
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

export function showComparison(cmp) {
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
  // With a link on either ship, its counts too (an ideal link counts 0).
  const link = m.link || c.link ? linkRows() : [];
  const all = [...state.cmpRows, ...link];
  const rows = $('cmp-rows');
  if (rows.children.length !== all.length) {
    rows.innerHTML = all.map(([label, key]) => `<tr data-metric="${key}"><th scope="row">${label}</th><td></td><td></td><td></td></tr>`).join('');
  }
  const value = (metrics, key) => {
    if (!key.startsWith('link.')) return metrics[key];
    const [, channel, stat] = key.split('.');
    return metrics.link ? metrics.link[channel][stat] : 0;
  };
  all.forEach(([, key, whole, settled], i) => {
    const cells = rows.children[i].children;
    const none = settled && (!m.error_samples || !c.error_samples);
    cells[1].textContent = none && !m.error_samples ? '–' : formatMetric(value(m, key), whole);
    cells[2].textContent = none && !c.error_samples ? '–' : formatMetric(value(c, key), whole);
    cells[3].textContent = none ? '–' : formatDiff(value(c, key) - value(m, key), whole);
  });
}

// The link's rows of the table (docs/MODEL.md, section 14), one a statistic
// and channel (the schema's channels): [label, key, whole, settled].
const LINK_STATS = [['lost', 'lost'], ['not_sent_budget', 'not sent (budget)'], ['stale', 'stale'],
  ['max_samples_since_agreed', 'samples behind, max']];
const linkRows = () => LINK_STATS.flatMap(([stat, text]) => state.channels.map(({ suffix, label }) =>
  [`link ${label}: ${text}`, `link.${suffix}.${stat}`, true, false]));

export async function setComparison(method, body) {
  $('cmp-error').textContent = '';
  const r = await api(method, `/api/sessions/${state.id}/comparison`, body);
  if (!r.ok) {
    $('cmp-error').textContent = refusal(r);
    return r;
  }
  if (method === 'DELETE') showComparison(null);
  else showComparison(r.json.comparison);
  updateUrl();
  return r;
}

export function wireComparison() {
  $('cmp-unquantized').addEventListener('click', () => setComparison('PUT', { chi: 0 }));
  $('cmp-input-only').addEventListener('click', () => setComparison('PUT', { chi_psi: 0, chi_r: 0 }));
  $('cmp-half').addEventListener('click', () => {
    const p = state.params;
    setComparison('PUT', { chi_psi: p.chi_psi / 2, chi_r: p.chi_r / 2, chi_tau: p.chi_tau / 2 });
  });
  $('cmp-ideal-link').addEventListener('click', () => setComparison('PUT', { delay: 0, jitter: 0, loss: 0, budget: 0 }));
  $('cmp-epsilon').addEventListener('click', () => {
    const v = $('cmp-epsilon-value').value.trim();
    setComparison('PUT', { epsilon: v === '' ? v : Number(v) });
  });
  $('cmp-epsilon-value').addEventListener('input', () => { $('cmp-epsilon-value').dataset.edited = '1'; });
  $('cmp-remove').addEventListener('click', () => setComparison('DELETE'));
  $('cmp-swap').addEventListener('click', async () => {
    $('cmp-error').textContent = '';
    const r = await api('POST', `/api/sessions/${state.id}/comparison/swap`, {});
    if (!r.ok) { $('cmp-error').textContent = refusal(r); return; }
    state.buffer.swapUpTo(r.json.t);  // the samples held so far; later ones arrive swapped
    applyAnswer(r.json);
    state.dirty = true;
  });
  $('cmp-show').addEventListener('change', () => { state.plots.setShowComparison($('cmp-show').checked); state.dirty = true; });
}

onAnswer((a) => {
  showComparison(a.comparison);
  updateUrl();  // the link carries the comparison too
});
onStreamEvent((ev) => showComparison(ev.comparison));
