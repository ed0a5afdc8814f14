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
