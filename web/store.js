// The page's one store: every field the panels share, declared here, and the
// one function that applies a session's answer (a created session, a detail,
// a change's answer) and the one that hands a stream event to the panels.
// Panels subscribe; none of them writes another's fields.
export const $ = (id) => document.getElementById(id);

export const state = {
  // From /api/schema, once.
  schema: null,      // parameter rows by key
  order: [],         // parameter rows in table order
  ship: null,        // the picture and its settings
  streamCaps: null,  // the stream's rate and size limits
  paperParams: null, // the paper's setting
  cmpRows: [],       // the comparison table's rows, from the schema's metric table
  channels: [],      // the quantized channels, {suffix, label}, from the same table
  // The session shown.
  id: null,
  token: null,       // null when following: read-only
  follow: false,
  joined: null,      // the class code this page joined with (?join=CODE), or null
  params: null,      // in force
  sensitivity: null, // how much τ moves a level of Q(ψ) and Q(r)
  paramsVersion: 0,
  timeScale: 1,
  status: 'connecting',
  metrics: null,
  note: null,        // the latest note reached
  comparison: null,  // the comparison lane's state, or null
  cmpMetrics: null,
  // Its samples and how they are drawn.
  buffer: null,      // made from the schema's streamed columns
  latest: null,      // newest sample (columns of one row)
  plots: null,
  fixedScene: null,  // a scene file shown instead of the live ship
  dirty: false,
  frozen: false,
  windowSeconds: 30,
  es: null,
  history: [],       // [wall ms, sim t, messages...] for per-second rates
  stats: { busyMs: 0, frames: 0, events: 0, since: performance.now() },
};
Object.seal(state);  // a field not declared above is a mistake

// A request to the API: its answer's status and JSON. `token`: the bearer
// token to send (by default the page's session's, on a change).
export async function api(method, path, body, token = method !== 'GET' ? state.token : null) {
  const headers = { 'Content-Type': 'application/json' };
  if (token) headers.Authorization = `Bearer ${token}`;
  const res = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await res.text();
  let json = null;
  try { json = text ? JSON.parse(text) : null; } catch { json = null; }
  return { ok: res.ok, status: res.status, json };
}

// Why the server refused a request (api's answer), in its words.
export const refusal = (r) => (r.json && r.json.error) || `HTTP ${r.status}`;

export function banner(text) {
  const b = $('banner');
  b.hidden = !text;
  b.textContent = text || '';
}

const answerListeners = [];
const eventListeners = [];
// fn(answer) after every session answer; fn(event) after every stream event.
export const onAnswer = (fn) => answerListeners.push(fn);
export const onStreamEvent = (fn) => eventListeners.push(fn);

// A session's state as the server answered it (GET, POST, PATCH, PUT,
// control): its fields into the store, then every panel that shows them.
export function applyAnswer(a) {
  // A key the answer leaves out is at its default (a key beyond the paper
  // is listed only when it is not).
  state.params = { ...Object.fromEntries(state.order.map((r) => [r.key, r.default])), ...a.params };
  state.sensitivity = a.sensitivity;
  state.paramsVersion = a.params_version;
  state.timeScale = a.time_scale;
  state.status = a.status;
  if (a.metrics) state.metrics = a.metrics;
  for (const fn of answerListeners) fn(a);
}

export function applyStreamEvent(ev) {
  state.metrics = ev.metrics;
  state.status = ev.status;
  for (const fn of eventListeners) fn(ev);
}
