// The dashboard's side of classes: a teacher starts one from this run's
// setup, the chosen lesson or an experiment file, and its page opens
// (class.html, with the class's token kept in this browser); a student
// joins with a code (typed here, or from the link ?join=CODE) and gets a
// session of their own, with a line that names the class and says whether
// their run meets its challenge.
import { $, state, api, refusal } from './store.js';
import { nonDefaultParams } from './controls.js';

export const classTokenKey = (id) => `usv-class-token-${id}`;
// A code as the server reads it: without spaces and dashes, in capitals.
const normalized = (code) => code.replace(/[\s-]/g, '').toUpperCase();
const joinedKey = (code) => `usv-joined-${normalized(code)}`;
const CLASS_POLL_MS = 2000;

// A challenge in words ('' for none): "Challenge “title”: rms_heading_error < 0.01 and ...".
export function challengeText(ch) {
  if (!ch) return '';
  const goals = ch.goals.map((g) => `${g.metric} ${'below' in g ? '<' : '>'} ${'below' in g ? g.below : g.above}`).join(' and ');
  return `Challenge${ch.title ? ` “${ch.title}”` : ''}: ${goals}.`;
}

// The student's line: the class, their name, the challenge and whether they meet it.
async function showClassLine(id, name) {
  const line = $('class-line');
  try {
    const r = await api('GET', `/api/sessions/${id}/class`);
    if (!r.ok) { line.hidden = true; return; }
    const c = r.json;
    line.hidden = false;
    line.textContent = `Class “${c.title}”: you are ${name}.${c.challenge ? ` ${challengeText(c.challenge)}` : ''}${c.challenge ? (c.met ? ' Your run meets it.' : ' Not met yet.') : ''}`;
    line.dataset.met = String(!!c.met);
  } catch { /* the stream says when the server is gone */ }
  setTimeout(() => showClassLine(id, name), CLASS_POLL_MS);
}

// Asks for a name (the code may be changed) and joins; resolves with the
// join's answer. A page reloaded after joining takes its session back.
export async function joinClass(code) {
  const kept = sessionStorage.getItem(joinedKey(code));
  if (kept) {
    const j = JSON.parse(kept);
    const r = await api('GET', `/api/sessions/${j.id}`);
    if (r.ok) {
      state.joined = normalized(code);
      showClassLine(j.id, j.name);
      return { ...r.json, token: j.token, name: j.name };
    }
    sessionStorage.removeItem(joinedKey(code));
  }
  const dialog = $('join-dialog');
  dialog.hidden = false;
  $('join-code-input').value = code;
  $('join-name').focus();
  return new Promise((resolve) => {
    $('join-form').addEventListener('submit', async function submit(e) {
      e.preventDefault();
      const typed = $('join-code-input').value.trim();
      const r = await api('POST', '/api/join', { code: typed, name: $('join-name').value });
      if (!r.ok) { $('join-error').textContent = refusal(r); return; }
      $('join-form').removeEventListener('submit', submit);
      dialog.hidden = true;
      sessionStorage.setItem(joinedKey(typed), JSON.stringify({ id: r.json.id, token: r.json.token || null, name: r.json.name }));
      state.joined = normalized(typed);
      showClassLine(r.json.id, r.json.name);
      resolve(r.json);
    });
  });
}

// The teacher's part of the experiment panel.
export function wireClassroom() {
  for (const row of state.order.filter((r) => r.type === 'number')) $('class-study').append(new Option(row.key, row.key));
  $('class-study').value = 'chi';
  $('class-form').addEventListener('submit', async (e) => {
    e.preventDefault();
    const body = { title: $('class-new-title').value.trim(), mode: $('class-mode').value, study: $('class-study').value };
    const from = $('class-from').value;
    if (from === 'setup') body.params = { ...nonDefaultParams(), ...(state.comparison ? { compare: state.comparison.overrides } : {}) };
    else if (from === 'lesson') {
      if (!$('lesson').value) { $('class-status').textContent = 'Choose a lesson first (above).'; return; }
      body.lesson = $('lesson').value;
    } else {
      const f = $('class-file').files[0];
      if (!f) { $('class-status').textContent = 'Choose an experiment file.'; return; }
      try { body.experiment = JSON.parse(await f.text()); } catch (err) { $('class-status').textContent = `${f.name} is not JSON: ${err.message}`; return; }
    }
    const r = await api('POST', '/api/classes', body);
    if (!r.ok) {
      $('class-status').textContent = `The class was refused: ${refusal(r)}`;
      return;
    }
    localStorage.setItem(classTokenKey(r.json.id), r.json.token);
    const page = `/class.html#${r.json.id}`;
    const a = $('class-open');
    a.href = page;
    a.hidden = false;
    $('class-status').textContent = `Class “${r.json.title}” started: code ${r.json.code}.`;
    window.open(page, '_blank');
  });
  $('class-from').addEventListener('change', () => { $('class-file').hidden = $('class-from').value !== 'file'; });
  $('join-other').addEventListener('submit', (e) => {
    e.preventDefault();
    const code = $('join-other-code').value.trim();
    if (code) location.href = `/?join=${encodeURIComponent(code)}`;
  });
}
