// Sign-in: the operator's token, entered once or carried in the address's `#token=...` (then taken
// out of the address bar), kept in sessionStorage. Without it the page is read-only and says so.
import { h } from '../dom.js';

const TOKEN_KEY = 'kelpie.token';
const OPERATOR_KEY = 'kelpie.operator';

/** The session: the token and operator name, and who wants to hear when they change. */
export function createSession() {
  const listeners = new Set();
  let refusedOnce = false;
  const fromFragment = new URLSearchParams(window.location.hash.slice(1)).get('token');
  if (fromFragment) {
    sessionStorage.setItem(TOKEN_KEY, fromFragment);
    history.replaceState(null, '', window.location.pathname + window.location.search);
  }
  const notify = () => listeners.forEach((fn) => fn());
  return {
    token: () => sessionStorage.getItem(TOKEN_KEY) || '',
    operator: () => sessionStorage.getItem(OPERATOR_KEY) || '',
    signedIn: () => Boolean(sessionStorage.getItem(TOKEN_KEY)),
    wasRefused: () => refusedOnce,
    signIn(token, operator) {
      sessionStorage.setItem(TOKEN_KEY, token.trim());
      if (operator) sessionStorage.setItem(OPERATOR_KEY, operator.trim());
      else sessionStorage.removeItem(OPERATOR_KEY);
      refusedOnce = false;
      notify();
    },
    signOut() {
      sessionStorage.removeItem(TOKEN_KEY);
      notify();
    },
    /** The gateway answered 401: the token is wrong or gone; ask for it again. */
    refused() {
      sessionStorage.removeItem(TOKEN_KEY);
      refusedOnce = true;
      notify();
    },
    onChange(fn) {
      listeners.add(fn);
    },
  };
}

/** The sign-in panel in `root`. */
export function mountSignIn(root, session) {
  const status = h('p', { class: 'sign-in-status', dataset: { testid: 'sign-in-status' }, role: 'status' });
  const token = h('input', { id: 'token-input', type: 'password', autocomplete: 'off', dataset: { testid: 'token-input' } });
  const operator = h('input', { id: 'operator-input', type: 'text', autocomplete: 'username', placeholder: 'operator', dataset: { testid: 'operator-input' } });
  const form = h('form', { class: 'sign-in-form', dataset: { testid: 'sign-in-form' } },
    h('label', { for: 'token-input' }, 'Operator token'), token,
    h('label', { for: 'operator-input' }, 'Name'), operator,
    h('button', { type: 'submit', dataset: { testid: 'sign-in-button' } }, 'Sign in'));
  const signOut = h('button', { type: 'button', dataset: { testid: 'sign-out-button' }, onclick: () => session.signOut() }, 'Sign out');
  form.addEventListener('submit', (e) => {
    e.preventDefault();
    if (!token.value.trim()) {
      token.focus();
      return;
    }
    session.signIn(token.value, operator.value);
    token.value = '';
  });
  root.append(status, form, signOut);

  function render() {
    const signedIn = session.signedIn();
    root.dataset.state = signedIn ? 'signed-in' : 'read-only';
    form.hidden = signedIn;
    signOut.hidden = !signedIn;
    if (signedIn) status.textContent = `Signed in${session.operator() ? ` as ${session.operator()}` : ''}: commands enabled`;
    else if (session.wasRefused()) status.textContent = 'The gateway refused the token: enter it again to command';
    else status.textContent = 'Read-only: sign in with the operator token to plan and command';
    if (!signedIn && session.wasRefused()) token.focus();
  }
  session.onChange(render);
  render();
}
