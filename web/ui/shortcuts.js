// The page's keyboard shortcuts: Ctrl+Z / Ctrl+Y (and Ctrl+Shift+Z) undo and redo the waypoint
// plan, Delete removes the selected waypoint, Escape cancels the map tool in use. Text fields keep their keys.
import { isTyping } from '../dom.js';

export function installShortcuts({ planner, tools }) {
  document.addEventListener('keydown', (e) => {
    if (e.key === 'Escape' && tools.active()) {
      tools.stop();
      e.preventDefault();
      return;
    }
    if (isTyping(e) || document.querySelector('dialog[open]')) return;
    const waypoints = planner.activeName() === 'waypoints' ? planner.active() : null;
    if (!waypoints) return;
    const mod = e.ctrlKey || e.metaKey;
    const key = e.key.toLowerCase();
    if (mod && key === 'z' && !e.shiftKey) {
      waypoints.undo();
      e.preventDefault();
    } else if (mod && (key === 'y' || (key === 'z' && e.shiftKey))) {
      waypoints.redo();
      e.preventDefault();
    } else if ((e.key === 'Delete' || e.key === 'Backspace') && !mod) {
      if (waypoints.deleteSelected()) e.preventDefault();
    }
  });
}
