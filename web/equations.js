// The loop's equations (the equations panel), with the gains in force.
import { $, state } from './store.js';

export function renderEquations() {
  if (!window.katex || !state.params) return;
  const p = state.params;
  const n = (v) => String(Number(v.toPrecision(4)));
  const eqs = [
    String.raw`\dot\psi = r,\quad \dot r = a_1 r + a_2 r^3 + \omega(t) + b\,Q(\tau),\quad a_1 = -\tfrac{1}{T},\ a_2 = -\tfrac{a}{T},\ b = \tfrac{K}{T} = ${n(p.K / p.T)} \quad (1\text{–}2)`,
    String.raw`Q(s) = \chi \left\lfloor \tfrac{s}{\chi} + \tfrac12 \right\rfloor,\quad \chi = ${n(p.chi)} \quad (3)`,
    String.raw`\breve\eta_1 = Q(\psi) - \psi_d,\qquad \breve{\bar x}_2 = -c_1\breve\eta_1 + \dot\psi_d,\quad c_1 = ${n(p.c1)} \quad (13,15)`,
    String.raw`\varsigma\,\dot{\breve\alpha} + \breve\alpha = \breve{\bar x}_2,\quad \varsigma = ${n(p.varsigma)}\,\text{s},\qquad \breve\eta_2 = Q(r) - \breve\alpha \quad (16,14)`,
    String.raw`\dot z_1 = z_2 + \tfrac{3}{\varepsilon}(Q(\psi) - z_1),\ \dot z_2 = z_3 + b\tau + \tfrac{3}{\varepsilon^2}(Q(\psi) - z_1),\ \dot z_3 = \tfrac{1}{\varepsilon^3}(Q(\psi) - z_1),\quad \varepsilon = ${n(p.epsilon)} \quad (17)`,
    String.raw`\tau = \frac{-\hat\sigma + \dot{\breve\alpha} - c_2\breve\eta_2}{b},\quad \hat\sigma = z_3,\quad c_2 = ${n(p.c2)} \quad (18)`,
  ];
  $('equations').innerHTML = '';
  for (const e of eqs) {
    const div = document.createElement('div');
    window.katex.render(e, div, { displayMode: true, throwOnError: false });
    $('equations').append(div);
  }
}
