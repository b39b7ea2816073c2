// One confirmation dialog for the page (stop, abort, replacing a running plan): a modal <dialog>
// that answers a promise with true (confirmed) or false. Owns only its dialog element.
import { h } from '../dom.js';

export function createConfirm(dialogEl) {
  const title = h('h2', { id: 'confirm-title' });
  const body = h('div', { class: 'confirm-body', dataset: { testid: 'confirm-body' } });
  const ok = h('button', { type: 'button', value: 'ok', class: 'danger', dataset: { testid: 'confirm-ok' } }, 'Confirm');
  const cancel = h('button', { type: 'button', value: 'cancel', dataset: { testid: 'confirm-cancel' } }, 'Cancel');
  dialogEl.setAttribute('aria-labelledby', 'confirm-title');
  dialogEl.append(title, body, h('div', { class: 'confirm-buttons' }, cancel, ok));
  let resolve = null;
  const finish = (answer) => {
    if (!resolve) return;
    const r = resolve;
    resolve = null;
    if (dialogEl.open) dialogEl.close();
    r(answer);
  };
  ok.addEventListener('click', () => finish(true));
  cancel.addEventListener('click', () => finish(false));
  dialogEl.addEventListener('close', () => finish(false));

  /** Ask: {title, body (text or nodes), confirm (button text)}; resolves true when confirmed. */
  return function confirm({ title: t, body: b, confirm: label = 'Confirm' }) {
    finish(false);
    title.textContent = t;
    body.replaceChildren(...(Array.isArray(b) ? b : [b]));
    ok.textContent = label;
    dialogEl.showModal();
    cancel.focus();
    return new Promise((r) => {
      resolve = r;
    });
  };
}
