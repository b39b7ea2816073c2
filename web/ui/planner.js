// The planner: the waypoint editor and the inspection (farm) editor behind two tabs, one active at
// a time; the active one's plan is the one uploaded. Owns the tabs and which editor shows on the map.
import { h } from '../dom.js';

export function mountPlanner({ tabsEl, panes, editors, onChange }) {
  let active = 'waypoints';
  const tabs = new Map();
  for (const [name, label] of [['waypoints', 'Waypoints'], ['inspection', 'Farm inspection']]) {
    const tab = h('button', {
      type: 'button', role: 'tab', id: `tab-${name}`, 'aria-controls': panes[name].id, dataset: { testid: `tab-${name}` },
      onclick: () => activate(name),
    }, label);
    tab.addEventListener('keydown', (e) => {
      if (e.key === 'ArrowRight' || e.key === 'ArrowLeft') {
        const next = name === 'waypoints' ? 'inspection' : 'waypoints';
        activate(next);
        tabs.get(next).focus();
      }
    });
    tabs.set(name, tab);
    panes[name].setAttribute('role', 'tabpanel');
    panes[name].setAttribute('aria-labelledby', tab.id);
    tabsEl.append(tab);
  }
  tabsEl.setAttribute('role', 'tablist');
  tabsEl.setAttribute('aria-label', 'Plan kind');

  function activate(name) {
    active = name;
    for (const [n, tab] of tabs) {
      tab.setAttribute('aria-selected', String(n === name));
      tab.tabIndex = n === name ? 0 : -1;
      panes[n].hidden = n !== name;
      editors[n].setVisible(n === name);
    }
    onChange?.();
  }
  activate(active);

  return {
    active: () => editors[active],
    activeName: () => active,
    activate,
    /** Show a plan from elsewhere (the vehicle's) in the editor of its kind. */
    load(json) {
      if (json.inspection) {
        activate('inspection');
        editors.inspection.load(json);
      } else {
        activate('waypoints');
        editors.waypoints.load(editors.waypoints.fromJson(json));
      }
    },
  };
}
