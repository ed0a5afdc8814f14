// The session this page shows and its stream: made (or followed), its
// events into the sample buffer and the panels, its controls (pause, step,
// reset, speed), and a reconnection that starts again with the same setup
// when the server lost it.
import { $, state, api, applyAnswer, applyStreamEvent, banner, refusal } from './store.js';
import { nonDefaultParams } from './controls.js';

const KEEP_SECONDS = 60;

// A new session's answer (created, or replaying an experiment): it is now
// the page's session.
export function adoptSession(a) {
  state.id = a.id;
  $('session-id').textContent = a.id;
  state.token = a.token;
  state.buffer.clear();
  applyAnswer(a);
}

export async function createSession(params) {
  const r = await api('POST', '/api/sessions', { ...params, label: 'dashboard' });
  if (!r.ok) {
    // Parameters from a link that the server refuses: say so, and start from the defaults.
    if (r.status === 400 && Object.keys(params).length) {
      banner(`The link's parameters were refused (${r.json.error}); using the defaults.`);
      return createSession({});
    }
    throw new Error(refusal(r));
  }
  adoptSession(r.json);
}

export async function refreshSession() {
  const r = await api('GET', `/api/sessions/${state.id}`);
  if (r.ok) applyAnswer(r.json);
}

export async function control(body) {
  const r = await api('POST', `/api/sessions/${state.id}/control`, body);
  if (r.ok) applyAnswer(r.json);
  else banner(refusal(r));
  return r;
}

// The last event's id (the sample index of its last row) and its session:
// a stream opened again for the same session continues after it.
let lastEvent = { session: null, id: '' };

function onEvent(msg) {
  const t0 = performance.now();
  const ev = JSON.parse(msg.data);
  if (msg.lastEventId) lastEvent = { session: state.id, id: msg.lastEventId };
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
  applyStreamEvent(ev);
  if (ev.params_version !== state.paramsVersion) refreshSession();
  state.stats.busyMs += performance.now() - t0;
}

let reconnectTimer = null;
// What the banner says once the stream is open again ('' hides it): that
// the session was not kept, when a new one had to be started.
let afterReconnect = '';
export function openStream() {
  if (state.es) state.es.close();
  // About 250 samples per simulated second whatever the speed (up to the
  // server's 2000 a second), so the plots keep their density in sim time.
  const caps = state.streamCaps;
  const perSecond = Math.min(caps.samples_per_s_max, Math.round(caps.samples_per_s_default * Math.max(1, state.timeScale)));
  const resume = lastEvent.session === state.id && lastEvent.id ? `&last_event_id=${encodeURIComponent(lastEvent.id)}` : '';
  const es = new EventSource(`/api/sessions/${state.id}/stream?samples_per_s=${perSecond}${resume}`);
  state.es = es;
  es.onmessage = onEvent;
  es.onopen = () => {
    banner(afterReconnect);
    afterReconnect = '';
  };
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
      if (r.status === 404 && state.joined) {
        banner('The class has ended: your run ended with it.');
        return;
      }
      if (r.status === 404 && !state.follow) {
        // The server did not keep the session (no journal, or it was
        // reclaimed): start again with the same setup, and say so.
        await createSession(nonDefaultParams());
        afterReconnect = 'The server did not keep the session (it restarted without its journal, or ended it): this is a new run with the same setup.';
        openStream();
        return;
      }
      if (r.status === 404) { banner('The followed session has ended.'); return; }
    } catch { /* server still down */ }
    reconnect();
  }, 1000);
}
