// Depth and heading of the selected vehicle against their set-points over the last minutes (uPlot).
// Fed by the fleet stream; keeps a short history per vehicle so switching vehicles keeps the past.
import uPlot from 'uplot';
import { h, fmtClock } from '../dom.js';

/** How much history the plots show, s. */
export const WINDOW_S = 300;
/** Redraw period, ms: telemetry comes at 10 Hz, a person reads a plot at a glance. */
const REDRAW_MS = 500;

function makeBuffer() {
  return { t: [], depth: [], depthSet: [], heading: [], headingSet: [] };
}

/** Headings wrap at 360: a jump of more than half a turn is a gap, not a line across the plot. */
function pushHeading(arr, prev, value) {
  if (Number.isFinite(prev) && Number.isFinite(value) && Math.abs(value - prev) > 180) return null;
  return Number.isFinite(value) ? value : null;
}

export function mountPlots({ root, fleet }) {
  const buffers = new Map();
  const note = h('p', { class: 'note', dataset: { testid: 'plots-note' } });
  const depthEl = h('div', { class: 'plot', dataset: { testid: 'depth-plot' }, role: 'img', 'aria-label': 'Depth and its set-point over the last five minutes' });
  const headingEl = h('div', { class: 'plot', dataset: { testid: 'heading-plot' }, role: 'img', 'aria-label': 'Heading and its set-point over the last five minutes' });
  root.append(h('div', { class: 'plot-row' }, depthEl, headingEl), note);
  let sawSetpoint = false;

  const size = (el) => ({ width: Math.max(180, el.clientWidth || 300), height: 165 });
  const common = (title, label) => ({
    title,
    ...size(depthEl),
    legend: { show: false },
    cursor: { drag: { x: false, y: false } },
    axes: [{ stroke: '#333', grid: { stroke: '#e3e3e3' }, values: (u, splits) => splits.map((t) => fmtClock(t)) }, { stroke: '#333', label, grid: { stroke: '#e3e3e3' }, size: 50 }],
  });
  const depthPlot = new uPlot({
    ...common('Depth (m)', 'm'),
    scales: { x: { time: true }, y: { dir: -1, range: (u, min, max) => [Math.min(0, min ?? 0), Math.max(1, (max ?? 1) + 0.5)] } },
    series: [{}, { label: 'depth', stroke: '#1f5fa8', width: 2 }, { label: 'set-point', stroke: '#b8321a', width: 1.5, dash: [6, 4] }],
  }, [[], [], []], depthEl);
  const headingPlot = new uPlot({
    ...common('Heading (°)', '°'),
    scales: { x: { time: true }, y: { range: [0, 360] } },
    series: [{}, { label: 'heading', stroke: '#1f5fa8', width: 2 }, { label: 'set-point', stroke: '#b8321a', width: 1.5, dash: [6, 4] }],
  }, [[], [], []], headingEl);

  fleet.on('vehicle', (v) => {
    if (!Number.isFinite(v.depth_m)) return;
    if (!buffers.has(v.id)) buffers.set(v.id, makeBuffer());
    const b = buffers.get(v.id);
    const t = Number.isFinite(v.fix_time_unix_s) ? v.fix_time_unix_s : Date.now() / 1000;
    if (b.t.length && t <= b.t[b.t.length - 1]) return;
    b.t.push(t);
    b.depth.push(v.depth_m);
    b.depthSet.push(Number.isFinite(v.depth_setpoint_m) ? v.depth_setpoint_m : null);
    b.heading.push(pushHeading(b.heading, b.heading[b.heading.length - 1], v.heading_deg));
    b.headingSet.push(pushHeading(b.headingSet, b.headingSet[b.headingSet.length - 1], v.heading_setpoint_deg));
    if (Number.isFinite(v.depth_setpoint_m) || Number.isFinite(v.heading_setpoint_deg)) sawSetpoint = true;
    while (b.t.length && b.t[0] < t - WINDOW_S) Object.values(b).forEach((arr) => arr.shift());
  });

  function redraw() {
    const b = buffers.get(fleet.selectedId()) ?? makeBuffer();
    depthPlot.setData([b.t, b.depth, b.depthSet]);
    headingPlot.setData([b.t, b.heading, b.headingSet]);
    const setPoints = b.depthSet.filter((x) => x !== null).length;
    depthEl.dataset.points = String(b.t.length);
    depthEl.dataset.setpointPoints = String(setPoints);
    headingEl.dataset.points = String(b.t.length);
    note.textContent = sawSetpoint ? 'Solid: actual; dashed: set-point.' : 'Set-points: not available from this gateway (the actual values are shown).';
  }
  setInterval(redraw, REDRAW_MS);
  new ResizeObserver(() => {
    depthPlot.setSize(size(depthEl));
    headingPlot.setSize(size(headingEl));
  }).observe(root);
}
