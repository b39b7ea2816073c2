// Undo and redo over immutable states: a past, a present and a future. Pure; each call returns a
// new history and never changes the one it was given.

/** Most states kept to undo. */
export const MAX_UNDO = 200;

export function createHistory(present) {
  return { past: [], present, future: [] };
}

/** A new present; the redo future is dropped. Pushing the same object is a no-op. */
export function push(history, next) {
  if (next === history.present) return history;
  const past = [...history.past, history.present].slice(-MAX_UNDO);
  return { past, present: next, future: [] };
}

export function undo(history) {
  if (!history.past.length) return history;
  const past = history.past.slice(0, -1);
  return { past, present: history.past[history.past.length - 1], future: [history.present, ...history.future] };
}

export function redo(history) {
  if (!history.future.length) return history;
  const [present, ...future] = history.future;
  return { past: [...history.past, history.present], present, future };
}

export const canUndo = (history) => history.past.length > 0;
export const canRedo = (history) => history.future.length > 0;
