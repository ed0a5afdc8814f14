// The ship panel: the live scene of the newest sample drawn on the canvas
// (web/ship.js draws it as the server's renderers do), and its read-outs.
import { $, state } from './store.js';
import { drawShip } from './ship.js';

// The scene of the newest sample: its trail is the heading now and every
// trail_spacing_s back, as the server's frames and usv-snapshot draw it.
export function liveScene(view) {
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

export function showShip(scene) {
  const canvas = $('ship');
  const css = canvas.clientWidth || 360, dpr = window.devicePixelRatio || 1;
  if (canvas.width !== Math.round(css * dpr)) {
    canvas.width = Math.round(css * dpr);
    canvas.height = Math.round(css * dpr);
  }
  const b = drawShip(canvas, state.ship, scene);
  // What the canvas shows, as text: the scene itself (the JSON usv-snapshot
  // takes) on the element, and in words for a screen reader.
  canvas.dataset.scene = JSON.stringify(scene);
  canvas.setAttribute('aria-label', `The ship: heading ${scene.psi.toFixed(1)}°, desired ${scene.psi_d.toFixed(1)}°, rudder ${scene.rudder.toFixed(1)}°` +
    (scene.ghost ? `; the comparison ship: heading ${scene.ghost.psi.toFixed(1)}°, rudder ${scene.ghost.rudder.toFixed(1)}°` : ''));
  $('ro-psi').textContent = scene.psi.toFixed(2);
  $('ro-psi-d').textContent = scene.psi_d.toFixed(2);
  $('ro-rudder').textContent = scene.rudder.toFixed(2);
  $('ro-limit').textContent = b.limit;
  $('ro-saturated').hidden = !b.saturated;
}

// A scene file (usv-snapshot's --scene JSON) shown instead of the live ship,
// to see the dashboard's drawing of a golden image's scene; the keys and rules
// are usv-snapshot's (io::scene_from_json), a missing one is 0 as there.
const NUMBERS = ['psi', 'psi_d', 'rudder', 'rudder_command', 'rudder_limit', 'r'];
export function sceneFromJson(obj) {
  if (!obj || typeof obj !== 'object' || Array.isArray(obj)) throw new Error('Expected a JSON object describing the scene.');
  const scene = { psi: 0, psi_d: 0, rudder: 0, rudder_command: 0, rudder_limit: 0, r: 0, trail: [] };
  const finite = (v) => typeof v === 'number' && Number.isFinite(v);
  for (const [key, v] of Object.entries(obj)) {
    if (NUMBERS.includes(key)) {
      if (!finite(v)) throw new Error(`${key} must be a finite number.`);
      scene[key] = v;
    } else if (key === 'trail') {
      if (!Array.isArray(v) || v.length > 1000 || !v.every(finite)) throw new Error('trail must be an array of at most 1000 finite headings.');
      scene.trail = v;
    } else if (key === 'ghost') {
      if (!v || typeof v !== 'object' || Object.keys(v).length !== 2 || !finite(v.psi) || !finite(v.rudder)) {
        throw new Error('ghost must be an object with exactly the finite numbers psi and rudder.');
      }
      scene.ghost = { psi: v.psi, rudder: v.rudder };
    } else {
      throw new Error(`'${key}' is not a scene key (psi, psi_d, rudder, rudder_command, rudder_limit, r, trail, ghost).`);
    }
  }
  return scene;
}

export function initScenePicker() {
  const file = $('scene-file'), live = $('scene-live'), error = $('scene-error');
  file.addEventListener('change', async () => {
    const f = file.files[0];
    if (!f) return;
    error.textContent = '';
    try {
      const scene = sceneFromJson(JSON.parse(await f.text()));
      state.fixedScene = scene;
      showShip(scene);
      live.hidden = false;
      $('scene-shown').textContent = `Showing ${f.name}, not the live ship.`;
    } catch (e) {
      error.textContent = `${f.name}: ${e.message}`;  // the ship shown stays
    }
    file.value = '';  // the same file again is a change
  });
  live.addEventListener('click', () => {
    state.fixedScene = null;
    state.dirty = true;
    live.hidden = true;
    $('scene-shown').textContent = '';
  });
}
