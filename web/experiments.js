// The experiment panel and the note panel: lessons and experiment files
// replayed as a new session, this session's own experiment downloaded, and
// the latest note the run reached (followers see the same one at the same
// moment).
import { $, state, api, applyAnswer, onAnswer, onStreamEvent, refusal } from './store.js';
import { adoptSession, control, openStream } from './session.js';
import { downloadText as download } from './download.js';

// The latest note the run reached (followers see the same one at the same moment).
export function showNote(note, status) {
  state.note = note || null;
  $('note-panel').hidden = !note;
  if (!note) return;
  $('note-title').textContent = note.title;
  $('note-text').textContent = note.text;
  $('note-continue').hidden = state.follow || !(note.pause && status === 'paused');
}

// Replaces this page's session with one that replays `experiment`.
async function startExperiment(experiment, name) {
  $('experiment-status').textContent = '';
  const r = await api('POST', '/api/sessions', { experiment, label: 'dashboard' });
  if (!r.ok) {
    $('experiment-status').textContent = `${name} was refused: ${refusal(r)}`;
    return false;
  }
  const old = { id: state.id, token: state.token };
  adoptSession(r.json);
  openStream();
  $('experiment-status').textContent = `Replaying ${name}${experiment.title ? `: “${experiment.title}”` : ''}.`;
  // The page's old session is no longer shown: end it.
  if (old.id && old.token) fetch(`/api/sessions/${old.id}`, { method: 'DELETE', headers: { Authorization: `Bearer ${old.token}` } });
  return true;
}

async function openExperimentFile(file) {
  let experiment;
  try { experiment = JSON.parse(await file.text()); } catch (e) {
    $('experiment-status').textContent = `${file.name} is not JSON: ${e.message}`;
    return;
  }
  await startExperiment(experiment, file.name);
}

export async function wireExperiments() {
  $('btn-download-experiment').addEventListener('click', async () => {
    const r = await fetch(`/api/sessions/${state.id}/experiment`);
    if (!r.ok) { $('experiment-status').textContent = `No experiment: HTTP ${r.status}`; return; }
    download(`usv-experiment-${state.id}.json`, 'application/json', await r.text());
  });
  $('open-experiment').addEventListener('change', () => { const f = $('open-experiment').files[0]; if (f) openExperimentFile(f); });
  document.addEventListener('dragover', (e) => { if (!state.follow) e.preventDefault(); });
  document.addEventListener('drop', (e) => {
    if (state.follow) return;
    e.preventDefault();
    const f = e.dataTransfer && e.dataTransfer.files[0];
    if (f) openExperimentFile(f);
  });
  $('note-continue').addEventListener('click', () => control({ action: 'resume' }));
  // A note typed into the live run: every screen of the session shows it,
  // and the experiment keeps it at its sample.
  $('note-form').addEventListener('submit', async (e) => {
    e.preventDefault();
    const title = $('note-new-title').value.trim();
    if (!title) { $('experiment-status').textContent = 'A note needs a title.'; return; }
    const r = await api('POST', `/api/sessions/${state.id}/notes`,
      { title, text: $('note-new-text').value, pause: $('note-new-pause').checked });
    if (!r.ok) { $('experiment-status').textContent = `The note was refused: ${refusal(r)}`; return; }
    applyAnswer(r.json);
    $('note-new-title').value = '';
    $('note-new-text').value = '';
    $('experiment-status').textContent = 'Note added.';
  });
  const lessons = await (await fetch('/api/lessons')).json();
  for (const l of lessons.lessons) {
    const o = new Option(l.title, l.id);
    o.title = l.description;
    $('lesson').append(o);
  }
  $('btn-lesson').addEventListener('click', async () => {
    const id = $('lesson').value;
    if (!id) return;
    const r = await fetch(`/api/lessons/${id}`);
    if (r.ok) await startExperiment(await r.json(), `the lesson ${id}`);
  });
}

onAnswer((a) => showNote(a.note, a.status));
onStreamEvent((ev) => showNote(ev.note, ev.status));
