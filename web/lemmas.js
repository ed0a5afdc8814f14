// The lemmas panel: do Lemma 2, eq. (36) and eq. (42) hold over the window
// shown, after the settling time?
import { $, state } from './store.js';

// "holds" when every sample of the window after the settling time is within
// its bound (with a relative slack of 1e-9 for rounding), else "exceeded".
function badge(id, text, holds) {
  const el = $(id);
  el.textContent = `${text}: ${holds ? 'holds' : 'exceeded'}`;
  el.className = `badge ${holds ? 'holds' : 'exceeded'}`;
}
export function showLemmas(view) {
  const settle = state.params ? state.params.settle_time : 0;
  let l2 = true, l3 = true, xb = true, any = false;
  for (let i = 0; i < view.t.length; i++) {
    if (view.t[i] < settle) continue;
    any = true;
    if (view.eso_error_norm[i] > view.lemma2_bound[i] * (1 + 1e-9)) l2 = false;
    if (view.tau_gap[i] > view.tau_gap_bound[i] * (1 + 1e-9)) l3 = false;
    if (view.xbar2_gap[i] > view.xbar2_gap_bound[i] * (1 + 1e-9)) xb = false;
  }
  if (!any) {
    for (const id of ['badge-lemma2', 'badge-lemma3', 'badge-xbar2']) { $(id).textContent = 'after the settling time'; $(id).className = 'badge'; }
    return;
  }
  badge('badge-lemma2', 'Lemma 2', l2);
  badge('badge-lemma3', '(42)', l3);
  badge('badge-xbar2', '(36)', xb);
}
