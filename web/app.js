// USV Heading Lab dashboard: one session per page (or a followed one,
// read-only), a Server-Sent Events stream, controls built from /api/schema.
// Each panel of index.html is a module (web/controls.js, comparison.js,
// counters.js, chatter.js, lemmas.js, experiments.js, ship-panel.js, and
// batch.js for the batch views); they share one store (web/store.js). This
// module wires the buttons, the follower view and the drawing loop.
import { $, state, api, banner, onAnswer, onStreamEvent } from './store.js';
import { Plots, SampleBuffer } from './plots.js';
import { initBatchViews } from './batch.js';
import { downloadText as download } from './download.js';
import { buildControls, patch, paramsFromUrl } from './controls.js';
import { comparisonRows, setComparison, wireComparison } from './comparison.js';
import { wireExperiments } from './experiments.js';
import { explainChatter } from './chatter.js';
import { showLemmas } from './lemmas.js';
import { initScenePicker, liveScene, showShip } from './ship-panel.js';
import { adoptSession, control, createSession, openStream, refreshSession } from './session.js';
import { joinClass, wireClassroom } from './classroom.js';
import './counters.js';
import './link.js';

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
const TIME_SCALES = [0.1, 0.25, 0.5, 1, 2, 5, 10, 20, 50];  // offered where the schema's range allows

// The run's status in the header, from every answer and every event.
function showStatus(status, reason) {
  $('status').textContent = status === 'diverged' ? `diverged: ${reason}` : status;
  $('btn-pause').textContent = status === 'paused' ? 'Resume' : 'Pause';
}
onAnswer((a) => {
  showStatus(a.status, a.reason);
  $('sim-time').textContent = a.t.toFixed(3);
  $('time-scale').value = String(a.time_scale);
});
onStreamEvent((ev) => {
  showStatus(ev.status, ev.reason);
  if (ev.status === 'diverged') banner(`The run diverged: ${ev.reason} Reset to start again.`);
  else if ($('banner').textContent.startsWith('The run diverged')) banner('');
});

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
    $('panel-plots').dataset.redraws = String(state.stats.frames);
  }
  state.stats.busyMs += performance.now() - t0;
}

// ---- buttons ----
function wireButtons() {
  $('btn-pause').addEventListener('click', () => control({ action: state.status === 'paused' ? 'resume' : 'pause' }));
  $('btn-step').addEventListener('click', () => control({ action: 'step' }));
  $('btn-reset').addEventListener('click', () => { state.buffer.clear(); control({ action: 'reset' }); });
  $('time-scale').addEventListener('change', async () => {
    const r = await control({ time_scale: Number($('time-scale').value) });
    if (r.ok) openStream();  // a new per-second sample budget for the new speed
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

function enterFollowMode(id, why = `Following session ${id} read-only: you see its run live but cannot change it.`) {
  state.follow = true;
  state.id = id;
  $('session-id').textContent = id;
  const b = $('follow-banner');
  b.hidden = false;
  b.textContent = why;
  document.querySelectorAll('#panel-controls input, #panel-controls select, #group-link input, #btn-pause, #btn-step, #btn-reset, #compare-buttons button, #compare-buttons input, #cmp-swap, #cmp-remove, #open-experiment, #lesson, #btn-lesson, #note-form input, #btn-note, #class-form select, #class-form input, #btn-class')
    .forEach((el) => { el.disabled = true; });
}

async function main() {
  const schema = await (await fetch('/api/schema')).json();
  state.order = schema.params;
  state.ship = schema.ship;
  state.streamCaps = schema.stream;
  state.buffer = new SampleBuffer([...schema.stream.fields, ...schema.stream.link_fields, ...schema.comparison.fields]);
  const ts = $('time-scale');
  for (const v of TIME_SCALES.filter((x) => x >= schema.time_scale.min && x <= schema.time_scale.max)) {
    ts.append(new Option(`${v}×`, String(v), false, v === schema.time_scale.default));
  }
  state.schema = Object.fromEntries(schema.params.map((r) => [r.key, r]));
  buildControls();
  wireButtons();
  initScenePicker();
  wireComparison();
  await wireExperiments();
  state.plots = new Plots(window.uPlot, schema.columns);
  state.plots.onShown = () => { state.dirty = true; };
  state.paperParams = schema.paper;
  state.cmpRows = comparisonRows(schema.metrics);
  state.channels = schema.metrics.channels;
  initBatchViews({ api, state, uPlot: window.uPlot, patch, setComparison });
  $('lemmas-box').addEventListener('toggle', () => { state.plots.resize(); state.dirty = true; });
  wireClassroom();
  const query = new URLSearchParams(location.search);
  const follow = query.get('session'), join = query.get('join');
  if (join) {
    // A student: a run of their own from the class's setup, theirs to change
    // in a free class, the teacher's in a followed one.
    const j = await joinClass(join);
    if (j.token) adoptSession(j);
    else {
      enterFollowMode(j.id, 'Your run in the class: your teacher changes it, you watch it live.');
      await refreshSession();
    }
  } else if (follow) {
    enterFollowMode(follow);
    await refreshSession();
  } else {
    await createSession(paramsFromUrl());
  }
  openStream();
  requestAnimationFrame(frame);
}

main().catch((e) => banner(`Could not start: ${e.message}`));
