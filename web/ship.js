// The ship, top-down, on a 2D canvas: the picture that GET /api/schema serves
// under ship.picture (render/picture.hpp describes it and the OSMesa renderer
// draws the same one), filled in for one scene. This file only follows the
// picture's rules: frames, bindings and the seven shape kinds.
const DEG = Math.PI / 180;

const rgba = (c, alpha = c[3]) => `rgba(${Math.round(c[0] * 255)}, ${Math.round(c[1] * 255)}, ${Math.round(c[2] * 255)}, ${alpha})`;
const polar = (a, rho) => [rho * Math.sin(a * DEG), rho * Math.cos(a * DEG)];
const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));

// IEEE remainder, as C's remainder(): the quotient rounded half to even.
function remainder(x, y) {
  const n = x / y;
  let q = Math.round(n);
  if (Math.abs(n % 1) === 0.5) q = 2 * Math.round(n / 2);
  return x - q * y;
}

// The bindings of render/picture.hpp for a scene
// {psi, psi_d, rudder, rudder_command, rudder_limit, r, trail, ghost?: {psi, rudder}}.
export function bind(s, defaultLimit) {
  const limit = s.rudder_limit > 0 ? s.rudder_limit : defaultLimit;
  const err = remainder(s.psi - s.psi_d, 360);
  const mag = err === 0 ? 0 : clamp((Math.log10(Math.abs(err)) + 3) / 4, 0, 1);
  return {
    psi: s.psi,
    psi_d: s.psi_d,
    psi_error_end: s.psi_d + err,
    turn_end: s.psi + clamp(2 * s.r, -90, 90),
    rudder: clamp(s.rudder, -limit, limit),
    needle: clamp(s.rudder / limit, -1, 1) * 90,
    error_bar: (err < 0 ? -1 : 1) * mag,
    limit,
    saturated: s.rudder_command > limit || s.rudder_command < -limit,
    command_side: s.rudder_command > 0 ? 1 : -1,
    ghost: !!s.ghost,
    ghost_psi: s.ghost ? s.ghost.psi : 0,
    ghost_rudder: s.ghost ? clamp(s.ghost.rudder, -limit, limit) : 0,
    ghost_needle: s.ghost ? clamp(s.ghost.rudder / limit, -1, 1) * 90 : 0,
  };
}

const value = (a, b) => (typeof a === 'number' ? a : a.scale * b[a.binding] + a.offset);

export function drawShip(canvas, ship, scene) {
  const pic = ship.picture;
  const ctx = canvas.getContext('2d');
  const w = canvas.width, h = canvas.height, S = Math.min(w, h);
  const b = bind(scene, ship.rudder_limit_default);
  ctx.setTransform(1, 0, 0, 1, 0, 0);
  ctx.globalAlpha = 1;
  ctx.fillStyle = rgba(pic.background);
  ctx.fillRect(0, 0, w, h);

  // Each frame: its root's origin in pixels, its origin in the root (units of S, y up), its turn.
  const placed = {};
  const rot = (x, y, t) => [x * Math.cos(t * DEG) + y * Math.sin(t * DEG), -x * Math.sin(t * DEG) + y * Math.cos(t * DEG)];
  for (const f of pic.frames) {
    if (!f.parent) {
      placed[f.name] = { rx: f.origin[0] * w + f.origin[2] * S, ry: f.origin[1] * h + f.origin[3] * S, x: 0, y: 0, theta: 0 };
    } else {
      const p = placed[f.parent];
      const [ax, ay] = rot(f.at[0], f.at[1], p.theta);
      placed[f.name] = { rx: p.rx, ry: p.ry, x: p.x + ax, y: p.y + ay, theta: p.theta + value(f.rotate, b) };
    }
  }

  for (const e of pic.elements) {
    if ((e.show === 'saturated' && !b.saturated) || (e.show === 'ghost' && !b.ghost)) continue;
    const f = placed[e.frame];
    const m = e.mirror ? b.command_side : 1;
    const px = ([x, y]) => {
      const [u, v] = rot(m * x, y, f.theta);
      return [f.rx + S * (f.x + u), f.ry - S * (f.y + v)];
    };
    const color = pic.colors[b.saturated && e.color_saturated ? e.color_saturated : e.color];
    ctx.fillStyle = rgba(color);
    const fillPoly = (pts) => {
      ctx.beginPath();
      pts.forEach((p, i) => { const [x, y] = px(p); if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y); });
      ctx.closePath();
      ctx.fill();
    };
    const line = (a, c, width) => {
      const dx = c[0] - a[0], dy = c[1] - a[1], len = Math.hypot(dx, dy);
      if (len <= 0) return;
      const nx = -dy / len * width / 2, ny = dx / len * width / 2;
      fillPoly([[a[0] + nx, a[1] + ny], [c[0] + nx, c[1] + ny], [c[0] - nx, c[1] - ny], [a[0] - nx, a[1] - ny]]);
    };
    const disk = (c, r) => {
      const [x, y] = px(c);
      ctx.beginPath();
      ctx.arc(x, y, r * S, 0, 2 * Math.PI);
      ctx.fill();
    };
    switch (e.kind) {
      case 'polygon': fillPoly(e.points); break;
      case 'line': line(e.points[0], e.points[1], e.width); break;
      case 'disk': disk(e.points[0], e.radius); break;
      case 'arc': {
        const a0 = m * value(e.a0, b), a1 = m * value(e.a1, b);
        const lo = Math.min(a0, a1), hi = Math.max(a0, a1);
        if (hi - lo <= 1e-9) break;
        const [cx, cy] = px([0, 0]);
        const phi = (a) => (f.theta + a - 90) * DEG;  // compass -> canvas angle
        ctx.beginPath();
        ctx.arc(cx, cy, e.r1 * S, phi(lo), phi(hi), false);
        ctx.arc(cx, cy, e.r0 * S, phi(hi), phi(lo), true);
        ctx.closePath();
        ctx.fill();
        break;
      }
      case 'trail': {
        const n = scene.trail.length;
        scene.trail.forEach((psi, i) => {
          ctx.fillStyle = rgba(color, e.alpha0 + e.alpha1 * (i + 1) / n);
          disk(polar(psi, e.r0), e.radius);
        });
        break;
      }
      case 'gauge_ticks':
        for (let d = 0; d <= b.limit + 1e-9; d += e.spacing) {
          for (const sgn of [-1, 1]) {
            const a = sgn * d / b.limit * 90;
            line(polar(a, e.r0 - (d === 0 ? e.len0 : e.len1)), polar(a, e.r0), e.width);
          }
        }
        break;
      case 'bar': {
        const len = value(e.value, b) * e.r0, hw = e.width / 2;
        if (len !== 0) fillPoly([[0, -hw], [len, -hw], [len, hw], [0, hw]]);
        break;
      }
      default: break;
    }
  }
  return b;
}
