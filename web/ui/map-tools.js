// The map's one active tool (add waypoints, place end buoys, measure): map clicks go to it, Escape
// cancels it, its button shows it pressed. Tools register themselves; only one runs at a time.

export function createMapTools() {
  const tools = new Map();
  const listeners = new Set();
  let active = null;

  function stop() {
    if (!active) return;
    const tool = tools.get(active);
    active = null;
    tool.button.setAttribute('aria-pressed', 'false');
    tool.stop?.();
    listeners.forEach((fn) => fn(null));
  }

  function start(name) {
    stop();
    const tool = tools.get(name);
    if (!tool || tool.button.disabled) return;
    active = name;
    tool.button.setAttribute('aria-pressed', 'true');
    tool.start?.();
    listeners.forEach((fn) => fn(name));
  }

  return {
    /** A tool: {button, start(), stop(), click(latlng) -> handled}. Its button toggles it. */
    register(name, tool) {
      tools.set(name, tool);
      tool.button.addEventListener('click', () => (active === name ? stop() : start(name)));
    },
    attach(map) {
      map.on('click', (e) => {
        if (active) tools.get(active).click(e.latlng);
      });
    },
    start,
    stop,
    active: () => active,
    onChange: (fn) => listeners.add(fn),
  };
}
