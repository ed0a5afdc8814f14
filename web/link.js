// "The link" panel (docs/MODEL.md, section 14): what each channel's link
// did, from the stream's metrics.link (present only when the link is on).
import { $, state, onStreamEvent } from './store.js';

const COUNTS = ['sent', 'lost', 'not_sent_budget', 'stale', 'delivered'];
const num = (v, digits) => (Number.isInteger(v) ? String(v) : v.toPrecision(digits));

function showLink(ev) {
  const link = ev.metrics && ev.metrics.link;
  $('link-table').hidden = !link;
  $('link-status').textContent = link ? 'Since the run started (a reset starts the counts again):'
    : 'The link is the paper’s ideal one: every message arrives at once. Give a channel a delay, a loss or a budget below.';
  if (!link) return;
  $('link-rows').replaceChildren(...state.channels.map(({ suffix: key, label }) => {
    const c = link[key], tr = document.createElement('tr');
    tr.dataset.channel = key;
    const th = document.createElement('th');
    th.scope = 'row';
    th.textContent = label;
    tr.append(th);
    for (const v of [...COUNTS.map((k) => c[k]), Math.round(c.bits_per_s), c.mean_abs_gap, c.max_abs_gap, c.max_samples_since_agreed]) {
      const td = document.createElement('td');
      td.textContent = num(v, 3);
      tr.append(td);
    }
    return tr;
  }));
}

onStreamEvent(showLink);
