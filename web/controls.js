// The parameters panel: a control for every row of the parameter table
// (sliders, numbers, choices), the values in force, the changes waiting for
// a reset, and the page's URL, which carries every value not at its default.
import { $, state, api, applyAnswer, onAnswer } from './store.js';
import { renderEquations } from './equations.js';

const MAIN_KEYS = ['chi', 'c1', 'c2', 'varsigma', 'epsilon'];
const CHANNEL_KEYS = ['chi_psi', 'chi_r', 'chi_tau'];  // in a "per channel" disclosure under chi
const DISTURBANCE_KEYS = ['omega_bias', 'omega_amp', 'omega_period'];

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

export function buildControls() {
  for (const row of state.order) {
    if (row.key === 'scenario') {
      for (const c of row.choices) $('scenario').append(new Option(c, c));
      $('scenario').title = row.description;
      $('scenario').addEventListener('change', () => patch({ scenario: $('scenario').value }, 'scenario'));
      continue;
    }
    const group = MAIN_KEYS.includes(row.key) ? 'group-main' : CHANNEL_KEYS.includes(row.key) ? 'group-channels'
      : DISTURBANCE_KEYS.includes(row.key) ? 'group-disturbance' : row.group === 'link' ? 'group-link' : 'group-advanced';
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
export function showParams(force = null) {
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

export function showPending(pending) {
  const keys = Object.keys(pending || {});
  $('pending').hidden = keys.length === 0;
  $('pending').textContent = keys.length ? `Waiting for reset: ${keys.map((k) => `${k} = ${pending[k]}`).join(', ')}` : '';
}

function clearErrors() {
  document.querySelectorAll('.param .error').forEach((e) => { e.textContent = ''; });
}

export async function patch(change, key) {
  if (state.follow) return;
  clearErrors();
  const r = await api('PATCH', `/api/sessions/${state.id}/params`, change);
  if (r.ok) {
    applyAnswer(r.json);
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

export function nonDefaultParams() {
  const out = {};
  if (!state.params) return out;
  for (const row of state.order) if (state.params[row.key] !== row.default) out[row.key] = state.params[row.key];
  return out;
}

export function updateUrl() {
  if (state.follow) return;
  // A student's page keeps its class's code: reloaded, it takes its run back.
  const q = new URLSearchParams(state.joined ? { join: state.joined } : nonDefaultParams());
  if (state.comparison && !state.joined) q.set('compare', JSON.stringify(state.comparison.overrides));
  const url = `${location.pathname}${q.toString() ? `?${q}` : ''}`;
  history.replaceState(null, '', url);
  $('follow-link').textContent = `${location.origin}${location.pathname}?session=${state.id}`;
}

export function paramsFromUrl() {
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

onAnswer((a) => {
  showPending(a.pending_on_reset);
  showParams();
});
