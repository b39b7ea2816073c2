// Commands for the selected vehicle: start, pause, resume, stop, abort (stop and abort ask first)
// and clearing a latched emergency. Each shows the vehicle's answer: accepted, rejected, no answer.
import { h } from '../dom.js';

const COMMANDS = [
  { command: 'start', label: 'Start' },
  { command: 'pause', label: 'Pause' },
  { command: 'resume', label: 'Resume' },
  { command: 'stop', label: 'Stop', confirm: 'Stop the plan? The vehicle ends it where it is and does not resume it.' },
  { command: 'abort', label: 'Abort', confirm: 'Abort? The vehicle surfaces at once (an emergency, latched until cleared).', danger: true },
  { command: 'clear_emergency', label: 'Clear emergency', confirm: 'Clear the latched emergency? Do so only once its cause is dealt with.' },
];

/** What an answer means for a person, and its outcome for the page's tests and styles. */
export function describeAnswer(res) {
  if (res.ok) {
    const ack = res.body;
    return ack.accepted
      ? { outcome: 'accepted', text: `${ack.command}: accepted${ack.reason ? ` (${ack.reason})` : ''}, mode ${ack.mode}` }
      : { outcome: 'rejected', text: `${ack.command}: rejected: ${ack.reason ?? 'no reason given'}` };
  }
  if (res.status === 504) return { outcome: 'timeout', text: 'no answer from the vehicle (504)' };
  if (res.status === 401) return { outcome: 'unauthorized', text: 'refused: sign in with the operator token' };
  return { outcome: 'error', text: res.error };
}

export function mountCommands({ root, fleet, api, session, confirm, onDone }) {
  const result = h('output', { class: 'command-result', dataset: { testid: 'command-result' }, 'aria-live': 'polite' });
  const note = h('p', { class: 'note', dataset: { testid: 'commands-note' } });
  const buttons = new Map();
  const row = h('div', { class: 'button-row' });
  for (const c of COMMANDS) {
    const button = h('button', { type: 'button', class: c.danger ? 'danger' : '', dataset: { testid: `cmd-${c.command.replace('_', '-')}` } }, c.label);
    button.addEventListener('click', () => send(c, button));
    buttons.set(c.command, button);
    row.append(button);
  }
  root.append(note, row, result);

  async function send(c, button) {
    const v = fleet.selected();
    if (!v) return;
    if (c.confirm && !(await confirm({ title: `${c.label} ${v.id}`, body: c.confirm, confirm: c.label }))) {
      result.textContent = `${c.command}: not sent`;
      result.dataset.outcome = 'cancelled';
      return;
    }
    button.setAttribute('aria-busy', 'true');
    result.textContent = `${c.command}: waiting for ${v.id}…`;
    result.dataset.outcome = 'pending';
    const res = await api.command(v.id, c.command);
    button.removeAttribute('aria-busy');
    const answer = describeAnswer(res);
    result.textContent = `${v.id} ${answer.text}`;
    result.dataset.outcome = answer.outcome;
    button.dataset.outcome = answer.outcome;
    onDone?.();
  }

  function render() {
    const v = fleet.selected();
    const signedIn = session.signedIn();
    const usable = Boolean(v?.online) && signedIn;
    for (const [command, button] of buttons) {
      button.disabled = !usable;
      if (command === 'clear_emergency') button.hidden = v?.mode !== 'emergency';
    }
    if (!signedIn) note.textContent = 'Read-only: sign in to command.';
    else if (!v) note.textContent = 'Select a vehicle.';
    else if (!v.online) note.textContent = `${v.id} is offline.`;
    else note.textContent = `Commands go to ${v.id}.`;
  }
  fleet.on('select', render);
  fleet.on('vehicle', (v) => {
    if (v.id === fleet.selectedId()) render();
  });
  session.onChange(render);
  render();
}
