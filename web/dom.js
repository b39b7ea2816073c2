// Small DOM helpers shared by the page's panels: build elements, format numbers for a person.
// No state of its own.

/** An element: h('button', {class: 'x', dataset: {testid: 'y'}, onclick}, 'text', child). */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'dataset') Object.assign(el.dataset, v);
    else if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
    else if (k === 'class') el.className = v;
    else if (k in el && typeof v !== 'string') el[k] = v;
    else el.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children.flat()) if (c !== null && c !== undefined && c !== false) el.append(c);
  return el;
}

/** A number with a unit, or a dash when it is not known. */
export function fmt(x, digits, unit = '') {
  return Number.isFinite(x) ? `${x.toFixed(digits)}${unit ? ` ${unit}` : ''}` : '–';
}

/** A duration for a person: `45 s`, `12 min 5 s`, `1 h 3 min`. */
export function fmtDuration(s) {
  if (!Number.isFinite(s)) return '–';
  if (s < 60) return `${Math.round(s)} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`;
  return `${Math.floor(s / 3600)} h ${Math.round((s % 3600) / 60)} min`;
}

/** A time of day from Unix seconds, `14:03:27`. */
export function fmtClock(unixS) {
  return Number.isFinite(unixS) ? new Date(unixS * 1000).toLocaleTimeString([], { hour12: false }) : '–';
}

/** Whether a key event comes from a place where typing means text (inputs keep their own keys). */
export function isTyping(event) {
  const t = event.target;
  return t instanceof HTMLElement && (t.isContentEditable || ['INPUT', 'TEXTAREA', 'SELECT'].includes(t.tagName));
}

/** Read a file the operator picked as text. */
export function readFileText(file) {
  return file.text();
}

/** Offer `text` to the operator as a file download. */
export function download(name, text, type = 'application/geo+json') {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = h('a', { href: url, download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}
