// The channel panel's counters: executions of τ and Q(τ), each channel's
// messages and bits over the last second, the real-time factor.
import { $, state, onStreamEvent } from './store.js';

function updateCounters(ev) {
  const m = ev.metrics;
  $('sim-time').textContent = ev.t.toFixed(3);
  $('executions-tau').textContent = m.executions_tau;
  $('executions-q-tau').textContent = m.executions_q_tau;
  $('rms-error').textContent = m.error_samples ? m.rms_heading_error.toPrecision(3) : '–';
  // Per channel: messages, and per second of sim time over the last second
  // (the bits come from the server, which counts them over its last second).
  const lastS = Math.min(1, ev.t) || 1;
  for (const c of ['q_psi', 'q_r', 'q_tau']) {
    const id = c.replaceAll('_', '-');
    $(`messages-${id}`).textContent = m[`messages_${c}`];
    $(`bits-fixed-${id}`).textContent = Math.round(m[`bits_last_s_fixed_${c}`] / lastS);
    $(`bits-delta-${id}`).textContent = Math.round(m[`bits_last_s_delta_${c}`] / lastS);
  }
  const now = performance.now();
  state.history.push([now, ev.t, m.messages_q_psi, m.messages_q_r, m.messages_q_tau]);
  while (state.history.length > 2 && now - state.history[0][0] > 1000) state.history.shift();
  const [w0, t0, a0, b0, c0] = state.history[0];
  const dw = (now - w0) / 1000, dt = ev.t - t0;
  if (dw > 0.3 && dt > 0) {
    $('rtf').textContent = (dt / dw).toFixed(2);
    $('rate-q-psi').textContent = Math.round((m.messages_q_psi - a0) / dt);
    $('rate-q-r').textContent = Math.round((m.messages_q_r - b0) / dt);
    $('rate-q-tau').textContent = Math.round((m.messages_q_tau - c0) / dt);
  }
}

onStreamEvent(updateCounters);
