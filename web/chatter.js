// The chatter panel ("Why does Q(τ) chatter?"): how far a level of Q(ψ)
// and of Q(r) moves τ, and which of τ's terms moved it most over the last
// second.
import { $, state } from './store.js';

const TERMS = [['tau_observer', 'the observer term −σ̂/b'], ['tau_filter', 'the filter term α̇/b'], ['tau_damping', 'the damping term −c₂η₂/b']];
export function explainChatter(view) {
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
