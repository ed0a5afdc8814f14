// The ship, top-down, on a 2D canvas: hull turned to psi, the desired-heading
// marker, the rudder at Q(tau) (at its limit and marked when saturated), and a
// short trail of past headings. Compass convention: 0 up, clockwise positive.
const DEG = Math.PI / 180;

export function drawShip(canvas, s) {
  const ctx = canvas.getContext('2d');
  const dpr = window.devicePixelRatio || 1;
  const css = canvas.clientWidth || 360;
  if (canvas.width !== Math.round(css * dpr)) {
    canvas.width = Math.round(css * dpr);
    canvas.height = Math.round(css * dpr);
  }
  const S = canvas.width, c = S / 2, R = 0.40 * S;
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.fillStyle = '#0b2a4a';
  ctx.fillRect(0, 0, S, S);
  const polar = (deg, rho) => [c + rho * Math.sin(deg * DEG), c - rho * Math.cos(deg * DEG)];

  // Compass ring, ticks every 10 degrees, labels every 30.
  ctx.strokeStyle = '#9fb3c8';
  ctx.lineWidth = 0.012 * S;
  ctx.beginPath();
  ctx.arc(c, c, R, 0, 2 * Math.PI);
  ctx.stroke();
  ctx.fillStyle = '#cfd9e6';
  ctx.font = `${Math.round(0.035 * S)}px system-ui, sans-serif`;
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  for (let d = 0; d < 360; d += 10) {
    const major = d % 30 === 0;
    const [x0, y0] = polar(d, R - (major ? 0.05 : 0.025) * S), [x1, y1] = polar(d, R);
    ctx.strokeStyle = d === 0 ? '#f25a4d' : '#e6ecf3';
    ctx.lineWidth = (major ? 0.007 : 0.0035) * S;
    ctx.beginPath();
    ctx.moveTo(x0, y0);
    ctx.lineTo(x1, y1);
    ctx.stroke();
    if (major) {
      const [tx, ty] = polar(d, R - 0.09 * S);
      ctx.fillText(String(d > 180 ? d - 360 : d), tx, ty);
    }
  }

  // Trail of past headings.
  const n = s.trail.length;
  s.trail.forEach((psi, i) => {
    const [x, y] = polar(psi, 0.93 * R);
    ctx.fillStyle = `rgba(90, 215, 240, ${0.15 + 0.85 * (i + 1) / n})`;
    ctx.beginPath();
    ctx.arc(x, y, 0.007 * S, 0, 2 * Math.PI);
    ctx.fill();
  });

  // Desired heading marker.
  const [tx, ty] = polar(s.psi_d, R - 0.005 * S);
  const [ax, ay] = polar(s.psi_d - 3.5, R + 0.06 * S), [bx, by] = polar(s.psi_d + 3.5, R + 0.06 * S);
  ctx.fillStyle = '#3ddc84';
  ctx.beginPath();
  ctx.moveTo(tx, ty);
  ctx.lineTo(ax, ay);
  ctx.lineTo(bx, by);
  ctx.closePath();
  ctx.fill();

  // Hull in the ship frame (x starboard, y forward, units of S).
  ctx.save();
  ctx.translate(c, c);
  ctx.rotate(s.psi * DEG);
  ctx.scale(S, -S);  // y forward = up on screen
  const limit = s.rudder_limit;
  const delta = Math.max(-limit, Math.min(limit, s.rudder));
  ctx.strokeStyle = s.saturated ? '#f22626' : '#ff8c1a';
  ctx.lineWidth = 0.018;
  ctx.lineCap = 'round';
  ctx.beginPath();
  ctx.moveTo(0, -0.20);
  ctx.lineTo(0.07 * Math.sin(delta * DEG), -0.20 - 0.07 * Math.cos(delta * DEG));
  ctx.stroke();
  ctx.fillStyle = '#e8e2d0';
  ctx.strokeStyle = '#333a40';
  ctx.lineWidth = 0.006;
  ctx.beginPath();
  [[0, 0.24], [0.05, 0.11], [0.05, -0.17], [0.04, -0.205], [-0.04, -0.205], [-0.05, -0.17], [-0.05, 0.11]]
    .forEach(([x, y], i) => (i ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
  ctx.closePath();
  ctx.fill();
  ctx.stroke();
  ctx.fillStyle = '#8c99a8';
  ctx.fillRect(-0.028, -0.11, 0.056, 0.09);
  ctx.restore();

  // Readouts.
  ctx.textAlign = 'left';
  ctx.font = `${Math.round(0.038 * S)}px system-ui, sans-serif`;
  ctx.fillStyle = '#e7edf5';
  ctx.fillText(`ψ ${s.psi.toFixed(2)}°`, 0.02 * S, 0.04 * S);
  ctx.fillStyle = '#3ddc84';
  ctx.fillText(`ψd ${s.psi_d.toFixed(2)}°`, 0.02 * S, 0.09 * S);
  ctx.textAlign = 'right';
  ctx.fillStyle = s.saturated ? '#ff5a5a' : '#ff9a2e';
  ctx.fillText(`rudder ${s.rudder.toFixed(2)}°`, 0.98 * S, 0.04 * S);
  if (s.saturated) {
    ctx.font = `bold ${Math.round(0.045 * S)}px system-ui, sans-serif`;
    ctx.fillText('SATURATED', 0.98 * S, 0.095 * S);
  }
  ctx.fillStyle = '#9fb0c6';
  ctx.font = `${Math.round(0.032 * S)}px system-ui, sans-serif`;
  ctx.fillText(`limit ±${limit}°`, 0.98 * S, 0.96 * S);
}
