// The page's colours for what JavaScript draws (plots, the sweep map), read
// from the CSS variables of web/style.css: the style sheet is the one place
// a colour is chosen.
const cache = new Map();
export function color(name) {
  if (!cache.has(name)) cache.set(name, getComputedStyle(document.documentElement).getPropertyValue(`--${name}`).trim());
  return cache.get(name);
}
